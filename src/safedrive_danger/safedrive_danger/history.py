"""Closing acceleration per track, with its uncertainty, from the tracked closing speed.

The tracker is a constant-velocity filter, so a braking lead car shows up as a closing
speed that keeps rising. Its rate of change over `window_s` is
a = (c(t) - c(t - window)) / window, and its 1-sigma is
sqrt(sigma_c(t)^2 + sigma_c(t - window)^2) / window from the tracker's own velocity
uncertainty at both ends. The filter's errors at the two instants are positively
correlated, so this sum over-states the difference's variance: a conservative sigma, which
is what a significance test wants. It works at any range: far away the tracker's sigma is
large and so is sigma_a; the decision of when a is significant is left to the caller
(fcw.py, one confidence per level).
"""
from collections import deque
import math


class ClosingAcceleration:
    def __init__(self, window_s, noise_floor_mps2, limit_mps2, min_fraction=0.8):
        self.window_s = window_s
        self.noise_floor_mps2 = noise_floor_mps2
        self.limit_mps2 = limit_mps2
        self.min_fraction = min_fraction    # shortest usable span, as a share of window_s
        self._tracks = {}

    def reset(self):
        self._tracks.clear()

    def update(self, stamp_s, closing_by_track):
        """Add {track_id: (closing m/s, std m/s) or None}; return {id: (a, sigma_a)}.

        a > 0: the gap closes faster and faster. sigma_a is inf while the history is too
        short. None (velocity not known well enough yet) restarts that track's history.
        Tracks not in this frame are forgotten, so a reused id starts fresh.
        """
        for track_id in list(self._tracks):
            if track_id not in closing_by_track:
                del self._tracks[track_id]
        result = {}
        for track_id, sample in closing_by_track.items():
            if sample is None:
                self._tracks.pop(track_id, None)
                result[track_id] = (0.0, math.inf)
                continue
            history = self._tracks.setdefault(track_id, deque())
            result[track_id] = self._update_track(history, stamp_s, *sample)
        return result

    def _update_track(self, history, stamp_s, closing, std):
        history.append((stamp_s, closing, std))
        while len(history) > 1 and history[1][0] <= stamp_s - self.window_s + 1e-6:
            history.popleft()          # keep one sample at or before the window start
        then_s, then_closing, then_std = history[0]
        span = stamp_s - then_s
        if span < self.min_fraction * self.window_s:
            return 0.0, math.inf
        accel = (closing - then_closing) / span
        sigma = max(math.hypot(std, then_std) / span, self.noise_floor_mps2)
        return float(max(min(accel, self.limit_mps2), -self.limit_mps2)), float(sigma)
