# SPDX-License-Identifier: Apache-2.0
"""Haptic level of a frame with hysteresis and a minimum on-time, so it does not flicker.

A higher level is taken at once (never delay a warning). A lower one only when the danger
is below the current level's threshold by `margin` and no frame has asked for the current
level (or more) for `min_on_time_s`.
"""
from safedrive_danger.levels import haptic_level, LEVEL_NONE


class LevelHysteresis:
    def __init__(self, min_on_time_s, margin):
        self.min_on_time_s = min_on_time_s
        self.margin = margin
        self.reset()

    def reset(self):
        self.level = LEVEL_NONE
        self._since_s = None

    def update(self, stamp_s, danger):
        raw = haptic_level(danger)
        if raw >= self.level:
            self.level, self._since_s = raw, stamp_s
            return self.level
        if self._since_s is not None and stamp_s < self._since_s:
            self._since_s = stamp_s          # time went backwards (bag loop): restart hold
        held_long_enough = self._since_s is None or \
            stamp_s - self._since_s >= self.min_on_time_s - 1e-9
        lower = haptic_level(danger + self.margin)   # level kept within the margin
        if lower < self.level and held_long_enough:
            self.level, self._since_s = lower, stamp_s
        return self.level
