# SPDX-License-Identifier: Apache-2.0
"""Missing camera frames, seen from the image stamps (no rclpy).

A best-effort image that the transport cannot carry (bigger than the shared-memory
segment, a congested link) never reaches the node, and DDS does not always report the
lost sample. The stamps do: the camera's period is steady, so an interval of several
periods means frames went missing before this node (lost, or replaced in the depth-1
queue while the node was busy: both are frames nobody looked at).
"""
from collections import deque
import statistics

HISTORY = 16          # intervals kept for the period estimate
MIN_HISTORY = 3       # intervals needed before gaps are judged
GAP_FACTOR = 1.5      # an interval this many periods long has frames missing


class FrameGaps:
    """Feed every image stamp; returns how many frames are missing before it."""

    def __init__(self):
        self.intervals_ns = deque(maxlen=HISTORY)
        self.last_ns = None
        self.missing_total = 0

    def period_ns(self):
        return statistics.median(self.intervals_ns) if len(self.intervals_ns) >= \
            MIN_HISTORY else None

    def add(self, stamp_ns):
        """Frames missing between the previous stamp and `stamp_ns` (0 when none)."""
        last, self.last_ns = self.last_ns, stamp_ns
        if last is None or stamp_ns <= last:   # first frame, or the stream restarted
            if last is not None:
                self.intervals_ns.clear()
            return 0
        interval = stamp_ns - last
        period = self.period_ns()
        if period and interval > GAP_FACTOR * period:
            missing = max(1, round(interval / period) - 1)
            self.missing_total += missing
            return missing
        self.intervals_ns.append(interval)
        return 0
