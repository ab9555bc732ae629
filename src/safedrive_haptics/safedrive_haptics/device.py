# SPDX-License-Identifier: Apache-2.0
"""The actuator's side of the SDH protocol (what the firmware does), with no I/O.

A valid command sets the pattern and arms a hold timer of hold_ms; when no newer valid
command arrives before it runs out, the device shows the fault pattern F on its own: the
host is dead, hung or unplugged, so the warning system is not working. The same happens
when no command at all arrives within POWER_ON_WAIT_S of power-on. Only the orderly stop
(`0` with hold_ms 0) switches the device off with no timer.
"""
from dataclasses import dataclass
from typing import Optional

from safedrive_haptics import protocol

POWER_ON_WAIT_S = 3.0       # silent this long after power-on, then F if no host spoke


@dataclass(frozen=True)
class PatternChange:
    old: str
    new: str
    seq: Optional[int]
    reason: str          # 'command', 'stop', 'hold expired' or 'no host since power-on'


class HapticDevice:
    def __init__(self, now=None):
        self.commands = 0
        self.rejected = 0
        self.reset(now)

    def on_line(self, line, now):
        """One received line -> (reply bytes, PatternChange or None)."""
        try:
            frame = protocol.parse_line(line)
        except protocol.ProtocolError as error:
            self.rejected += 1
            return protocol.encode_error(error.seq, error.code), None
        if not isinstance(frame, protocol.Command):
            self.rejected += 1
            return protocol.encode_error(None, protocol.ERR_SYNTAX), None
        self.commands += 1
        self.powered_on = False
        if frame.hold_ms == protocol.STOP_HOLD_MS:
            self.hold_until = None                 # orderly stop: off, no timer
            return protocol.encode_ack(frame.seq), self._set(frame.pattern, frame.seq, 'stop')
        self.hold_until = now + frame.hold_ms / 1000.0
        return protocol.encode_ack(frame.seq), self._set(frame.pattern, frame.seq, 'command')

    def tick(self, now):
        """PatternChange when the hold timer ran out (-> F), else None."""
        if self.hold_until is None and self.powered_on and now is not None:
            self.hold_until = now + POWER_ON_WAIT_S     # first tick after a reset: arm it
        if self.hold_until is not None and now >= self.hold_until:
            self.hold_until = None
            reason = 'no host since power-on' if self.powered_on else 'hold expired'
            self.powered_on = False
            return self._set(protocol.PATTERN_FAULT, None, reason)
        return None

    def reset(self, now=None):
        """Power cycle (a new port session): silent, F after POWER_ON_WAIT_S unless commanded."""
        self.pattern = protocol.PATTERN_OFF
        self.powered_on = True
        self.hold_until = None if now is None else now + POWER_ON_WAIT_S

    def _set(self, pattern, seq, reason):
        if pattern == self.pattern:
            return None
        change = PatternChange(self.pattern, pattern, seq, reason)
        self.pattern = pattern
        return change
