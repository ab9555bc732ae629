# SPDX-License-Identifier: Apache-2.0
"""Danger D -> haptic level (paper Table 3) and the minimum on-time that stops flicker."""
import math

LEVEL_NONE = 0
LEVEL_MAX = 3
EBA_DANGER = 10.0

# Lower bounds of D for levels 1, 2, 3 (Table 3: [7,8) 1, [8,9) 2, [9,10) 3).
LEVEL_THRESHOLDS = (7.0, 8.0, 9.0)


def level_for_danger(danger):
    """Table 3. D >= 10 also vibrates at level 3 (and asks for the brake, see eba_requested)."""
    if not math.isfinite(danger):
        raise ValueError(f'danger {danger} is not finite')
    level = LEVEL_NONE
    for candidate, threshold in enumerate(LEVEL_THRESHOLDS, 1):
        if danger >= threshold:
            level = candidate
    return level


def eba_requested(danger):
    return danger >= EBA_DANGER


class MinimumOnTime:
    """Keeps a level on for its minimum on-time after the last frame that asked for it.

    A higher level always takes over at once: a warning is never delayed, only its end.
    Counting from the last request (not from the start) also means that a quiet frame or
    two in a steady warning cannot switch it off and on again.
    """

    def __init__(self, min_on_s):
        if len(min_on_s) != LEVEL_MAX or any(t < 0 for t in min_on_s):
            raise ValueError(f'need {LEVEL_MAX} non-negative on-times (levels 1-3), '
                             f'got {list(min_on_s)}')
        self.min_on_s = tuple(float(t) for t in min_on_s)
        self.level = LEVEL_NONE
        self._since = -math.inf      # last time the current level was asked for

    def update(self, requested, now):
        """The level to vibrate at `now` (seconds) when `requested` is asked for."""
        if requested >= self.level:
            self.level, self._since = requested, now
        else:
            held = now - self._since
            if held >= self.min_on_s[self.level - 1]:
                self.level, self._since = requested, now
        return self.level

    def reset(self):
        self.level, self._since = LEVEL_NONE, -math.inf
