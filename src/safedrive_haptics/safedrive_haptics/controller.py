# SPDX-License-Identifier: Apache-2.0
"""What the actuator should do, from the stream of danger frames (no ROS, no I/O).

Level source: the level asked for is the higher of Table 3 applied to the frame's
max_danger and the danger node's own haptic_level (which adds its hysteresis). Taking the
higher of the two never warns less than either source says. The brake request is stricter:
only max_danger >= 10 asks for it, since a false brake is an intervention, not a warning.

Watchdog: no frame yet since start, no frame for longer than the timeout (on the caller's
clock, which must be a steady one, from the arrival of the last frame), a frame marked
invalid, or a D that is not finite or negative -> fault pattern, minimum on-time reset,
brake request withdrawn. The next good frame ends the fault. The pattern is F from the
very start: `0` ("no danger") is only ever sent because a valid frame said so.
"""
from dataclasses import dataclass, field
import math
from typing import Any, Optional

from safedrive_haptics.levels import eba_requested, level_for_danger, LEVEL_MAX, MinimumOnTime
from safedrive_haptics.protocol import PATTERN_FAULT

LEVEL_EBA = 4   # Danger.LEVEL_EBA: the danger node's "brake" level, vibrates as level 3


@dataclass
class DangerFrame:
    """The fields of safedrive_msgs/Danger the controller reads."""

    valid: bool
    max_danger: float
    track_id: int = 0
    haptic_level: int = 0
    invalid_reason: str = ''
    header: Any = None          # passed through to the brake request untouched


@dataclass(frozen=True)
class EbaChange:
    active: bool
    track_id: int
    danger: float
    header: Any


@dataclass
class Decision:
    pattern: str                                  # protocol pattern to send: '0'-'3' or 'F'
    fault_started: Optional[str] = None           # set once when a (new kind of) fault begins
    fault_cleared: bool = False                   # set once when good data returns
    eba: Optional[EbaChange] = None               # set when the brake request changes
    notes: list = field(default_factory=list)     # odd inputs worth one log line


class HapticController:
    def __init__(self, watchdog_timeout_s, min_on_s, now):
        if not watchdog_timeout_s > 0:
            raise ValueError(f'watchdog timeout must be > 0 s, got {watchdog_timeout_s}')
        self.watchdog_timeout_s = float(watchdog_timeout_s)
        self.hold = MinimumOnTime(min_on_s)
        self.started = now
        self.last_arrival = now
        self.received_any = False
        self.fault = None            # (kind, reason) while in fault; the first tick sets one
        self.requested_level = 0
        self.pattern = PATTERN_FAULT
        self.last_frame = None
        self.eba = None              # EbaChange of the active request, None when inactive

    def on_danger(self, frame, now):
        self.last_arrival = now
        self.received_any = True
        self.last_frame = frame
        notes = []
        if not frame.valid:
            return self._decide(now, ('invalid', f'danger marked invalid '
                                                 f'({frame.invalid_reason or "no reason"})'))
        if not math.isfinite(frame.max_danger):
            return self._decide(now, ('not finite', f'max_danger is {frame.max_danger}'))
        if frame.max_danger < 0:
            return self._decide(now, ('out of range',
                                      f'max_danger {frame.max_danger} < 0 (D is in [0, 10])'))
        node_level = int(frame.haptic_level)
        if node_level > LEVEL_EBA:
            notes.append(f'haptic_level {node_level} unknown; using Table 3 only')
            node_level = 0
        self.requested_level = max(level_for_danger(frame.max_danger),
                                   min(node_level, LEVEL_MAX))
        decision = self._decide(now, None, frame)
        decision.notes = notes
        return decision

    def tick(self, now):
        """Called periodically: ages the data and ends minimum on-times."""
        if not self.received_any:
            return self._decide(now, ('no data', f'no danger frame yet, '
                                                 f'{now - self.started:.2f} s since start'))
        age = now - self.last_arrival
        if age > self.watchdog_timeout_s:
            return self._decide(now, ('stale', f'danger stale: {age:.2f} s since the last '
                                               f'danger frame '
                                               f'(limit {self.watchdog_timeout_s:.2f} s)'))
        if self.fault is not None:
            # Still invalid (or not finite): keep the fault until a good frame comes.
            return self._decide(now, self.fault)
        return self._decide(now, None)

    def _decide(self, now, fault, frame=None):
        decision = Decision(pattern=PATTERN_FAULT)
        if fault is not None:
            if self.fault is None or self.fault[0] != fault[0]:
                decision.fault_started = fault[1]
            self.fault = fault
            self.hold.reset()
            decision.eba = self._set_eba(None)
        else:
            if self.fault is not None:
                decision.fault_cleared = True
                self.fault = None
            level = self.hold.update(self.requested_level, now)
            decision.pattern = str(level)
            if frame is not None:
                wanted = None
                if eba_requested(frame.max_danger):
                    wanted = EbaChange(True, int(frame.track_id), float(frame.max_danger),
                                       frame.header)
                decision.eba = self._set_eba(wanted)
        self.pattern = decision.pattern
        return decision

    def _set_eba(self, wanted):
        """Remember the new request; return the change to publish, or None."""
        current = self.eba
        self.eba = wanted
        if wanted is None:
            if current is None:
                return None
            last = self.last_frame
            return EbaChange(False, current.track_id,
                             last.max_danger if last is not None else current.danger,
                             last.header if last is not None else current.header)
        if current is None or current.track_id != wanted.track_id:
            return wanted
        return None
