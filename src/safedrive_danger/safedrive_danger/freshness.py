# SPDX-License-Identifier: Apache-2.0
"""Which ego speed goes with a tracks frame, and when it is too old to use.

Age is measured on the data clock, never the node clock: the speed's header stamp against
the tracks' header stamp (which is the camera image's). That works the same live, in a bag
replayed at any rate, and with KITTI's 2011 stamps, where the node clock says 2026. Twist
and images are stamped by different sensors at different instants, and the tracks arrive
after a pipeline delay (seconds on a slow CPU), so the speed used is the one, among those
of the last `history_s`, whose stamp is closest to the tracks' stamp; its distance in time
is the age compared with max_age_s.
"""
from collections import deque
from dataclasses import dataclass
import math


@dataclass
class EgoSpeed:
    speed_mps: float = math.nan
    reason: str = ''           # empty when the speed is usable

    @property
    def valid(self):
        return not self.reason


class EgoSpeedBuffer:
    def __init__(self, max_age_s, fallback_speed_mps=-1.0, history_s=5.0, size=2000,
                 max_speed_mps=70.0):
        self.max_age_s = max_age_s
        self.max_speed_mps = max_speed_mps      # faster is implausible for the car
        self.fallback_speed_mps = fallback_speed_mps     # < 0: no fallback
        self.history_s = history_s
        self._samples = deque(maxlen=size)                # (stamp_s, speed_mps)

    def add(self, stamp_s, speed_mps):
        """Store one measurement; return an error text when it is unusable, else ''."""
        # Negative speeds are kept: lidar odometry reads about -0.2 m/s at a standstill
        # (KITTI 0052), and reversing means no forward collision (the core uses max(v, 0)).
        if not math.isfinite(speed_mps):
            return f'ego speed {speed_mps!r} m/s is not a finite number'
        if abs(speed_mps) > self.max_speed_mps:
            return (f'ego speed {speed_mps!r} m/s is implausible (max_ego_speed_mps = '
                    f'{self.max_speed_mps} m/s)')
        if stamp_s <= 0.0:
            return 'ego speed message has no header stamp'
        if self._samples and stamp_s < self._samples[-1][0] - 1.0:
            self._samples.clear()          # time jumped back (bag loop): old ones are useless
        self._samples.append((stamp_s, speed_mps))
        while self._samples[0][0] < stamp_s - self.history_s:
            self._samples.popleft()
        return ''

    def clear(self):
        self._samples.clear()

    def speed_for(self, stamp_s):
        """EgoSpeed for a frame stamped `stamp_s`."""
        if not self._samples:
            return self._fallback('no ego speed received on vehicle/twist')
        sample_s, speed = min(self._samples, key=lambda s: abs(s[0] - stamp_s))
        offset = stamp_s - sample_s
        if offset > self.max_age_s:
            return self._fallback(f'ego speed is {offset:.3f} s older than the tracks '
                                  f'(max_ego_speed_age_s = {self.max_age_s} s)')
        if -offset > self.max_age_s:
            return self._fallback(f'ego speed is {-offset:.3f} s newer than the tracks: '
                                  'different clocks, or the tracks lag far behind')
        return EgoSpeed(speed)

    def _fallback(self, reason):
        if self.fallback_speed_mps >= 0.0:
            return EgoSpeed(self.fallback_speed_mps)
        return EgoSpeed(reason=reason)
