# SPDX-License-Identifier: Apache-2.0
"""The SDH wire protocol between the host and the haptic actuator (version 1).

Line-based ASCII in the style of NMEA 0183: `$<type>,<fields>*<checksum>\\r\\n`, where the
checksum is the XOR of every byte between `$` and `*`, as two upper-case hex digits.

Host -> device (a command, sent on every change and as the heartbeat):
    $SDH,1,<seq>,<pattern>,<hold_ms>*HH
Device -> host:
    $SDA,1,<seq>*HH               ack of command <seq>
    $SDE,1,<seq>,<code>*HH        command <seq> refused (seq empty if unreadable)

<pattern> is 0-3 (vibration levels) or F (fault pattern: the warning system is not
working). <hold_ms> is how long the device keeps the pattern without a newer frame; after
that it shows F on its own, so a host that dies or hangs can neither leave the wheel
shaking nor leave it silent as if there were no danger. The one way to switch the device
off for good is the orderly stop `0` with hold_ms 0 (a user's clean stop of the system).
See README.md for the full description.
"""
from dataclasses import dataclass

VERSION = 1
MAX_LINE_BYTES = 82          # the NMEA limit, '$' to '\n' included
SEQ_MODULO = 65536
MAX_HOLD_MS = 60000
STOP_HOLD_MS = 0             # with pattern 0 only: orderly stop, off until the next command

PATTERN_OFF = '0'
PATTERN_FAULT = 'F'
PATTERNS = ('0', '1', '2', '3', PATTERN_FAULT)

# Error codes of $SDE replies.
ERR_CHECKSUM = 1       # checksum missing or wrong
ERR_SYNTAX = 2         # not a well-formed $SDH frame
ERR_VERSION = 3        # protocol version not supported
ERR_PATTERN = 4        # unknown pattern
ERR_HOLD = 5           # hold_ms out of range
ERR_ACTUATOR = 6       # the device cannot vibrate (motor or driver fault)
ERROR_NAMES = {ERR_CHECKSUM: 'checksum', ERR_SYNTAX: 'syntax', ERR_VERSION: 'version',
               ERR_PATTERN: 'pattern', ERR_HOLD: 'hold', ERR_ACTUATOR: 'actuator'}


class ProtocolError(ValueError):
    """A line that is not a valid frame; `code` is the $SDE error code that fits."""

    def __init__(self, message, code=ERR_SYNTAX, seq=None):
        super().__init__(message)
        self.code = code
        self.seq = seq


@dataclass(frozen=True)
class Command:
    seq: int
    pattern: str
    hold_ms: int


@dataclass(frozen=True)
class Ack:
    seq: int


@dataclass(frozen=True)
class DeviceError:
    seq: object            # int, or None when the device could not read the sequence
    code: int


def checksum(body):
    value = 0
    for byte in body.encode('ascii'):
        value ^= byte
    return value


def _frame(body):
    return f'${body}*{checksum(body):02X}\r\n'.encode('ascii')


def encode_command(seq, pattern, hold_ms):
    if pattern not in PATTERNS:
        raise ValueError(f'unknown pattern {pattern!r}; expected one of {PATTERNS}')
    if int(hold_ms) == STOP_HOLD_MS and pattern != PATTERN_OFF:
        raise ValueError(f'hold_ms 0 (orderly stop) only with pattern {PATTERN_OFF}')
    return _frame(f'SDH,{VERSION},{seq % SEQ_MODULO},{pattern},{int(hold_ms)}')


def encode_ack(seq):
    return _frame(f'SDA,{VERSION},{seq}')


def encode_error(seq, code):
    return _frame(f'SDE,{VERSION},{"" if seq is None else seq},{code}')


def _parse_seq(text):
    if not text.isdigit() or int(text) >= SEQ_MODULO:
        raise ProtocolError(f'bad sequence number {text!r}')
    return int(text)


def parse_line(line):
    """One line (bytes, with or without CR LF) -> Command, Ack or DeviceError.

    Raises ProtocolError naming what is wrong; never anything else.
    """
    if len(line) > MAX_LINE_BYTES:
        raise ProtocolError(f'line of {len(line)} bytes; at most {MAX_LINE_BYTES}')
    try:
        text = line.decode('ascii').rstrip('\r\n')
    except UnicodeDecodeError:
        raise ProtocolError('non-ASCII bytes') from None
    if not text.startswith('$') or '*' not in text:
        raise ProtocolError(f'no $...* frame in {text!r}')
    body, _, given = text[1:].rpartition('*')
    fields = body.split(',')
    if len(given) != 2 or given.upper() != given or not _is_hex(given) \
            or int(given, 16) != checksum(body):
        raise ProtocolError(f'bad checksum {given!r} for {body!r}', ERR_CHECKSUM)
    kind = fields[0]
    if kind not in ('SDH', 'SDA', 'SDE'):
        raise ProtocolError(f'unknown frame type {kind!r}')
    if len(fields) < 2 or fields[1] != str(VERSION):
        raise ProtocolError(f'unsupported version in {body!r}', ERR_VERSION)
    if kind == 'SDH' and len(fields) == 5:
        seq = _parse_seq(fields[2])
        if fields[3] not in PATTERNS:
            raise ProtocolError(f'unknown pattern {fields[3]!r}', ERR_PATTERN, seq)
        if not fields[4].isdigit() or not (
                0 < int(fields[4]) <= MAX_HOLD_MS
                or (int(fields[4]) == STOP_HOLD_MS and fields[3] == PATTERN_OFF)):
            raise ProtocolError(f'hold_ms {fields[4]!r} not in 1..{MAX_HOLD_MS} '
                                f'(0 only with pattern {PATTERN_OFF})', ERR_HOLD, seq)
        return Command(seq, fields[3], int(fields[4]))
    if kind == 'SDA' and len(fields) == 3:
        return Ack(_parse_seq(fields[2]))
    if kind == 'SDE' and len(fields) == 4:
        seq = None if fields[2] == '' else _parse_seq(fields[2])
        if not fields[3].isdigit():
            raise ProtocolError(f'bad error code {fields[3]!r}')
        return DeviceError(seq, int(fields[3]))
    raise ProtocolError(f'unknown frame {body!r}')


def _is_hex(text):
    return all(c in '0123456789ABCDEF' for c in text)


class LineSplitter:
    """Cuts a byte stream into lines; drops runs longer than a frame can be.

    feed() returns the complete lines (ending in LF) found so far; a partial line waits
    for the rest. Bytes before a '$' are kept so parse_line can reject them by name.
    """

    def __init__(self, max_bytes=MAX_LINE_BYTES):
        self.max_bytes = max_bytes
        self._pending = bytearray()
        self.overflows = 0          # runs of bytes with no LF that were thrown away

    def feed(self, data):
        self._pending += data
        lines = []
        while True:
            end = self._pending.find(b'\n')
            if end < 0:
                break
            lines.append(bytes(self._pending[:end + 1]))
            del self._pending[:end + 1]
        if len(self._pending) > self.max_bytes:
            # Garbage without line ends: keep only a possible frame start at the tail.
            self.overflows += 1
            start = self._pending.rfind(b'$')
            keep = self._pending[start:] if start >= 0 else b''
            self._pending = bytearray(keep if len(keep) <= self.max_bytes else b'')
        return lines

    def clear(self):
        self._pending.clear()
