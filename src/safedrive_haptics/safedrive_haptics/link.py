# SPDX-License-Identifier: Apache-2.0
"""The serial link to the actuator: one I/O thread that owns the port (pyserial, no ROS).

The caller only sets the wanted pattern (command(), never blocks). The thread
- writes a frame at once when the pattern changes, and otherwise every heartbeat period;
- reads the device's replies, validates them and matches acks to sequence numbers;
- counts acks, missed acks (none within ack_timeout_s), device errors and garbage;
- on any port error (USB unplug, pty closed) closes the port and reopens it with
  exponential backoff, then resends the current pattern: no state is lost;
- sends the fault pattern by itself when the caller stops refreshing its command for
  stall_timeout_s, so a hung host process cannot leave an old level running;
- refuses a port that is not a character device, and drops (and retries later) a port on
  which nothing answers the first NO_ANSWER_FRAMES frames: a stale emulator link whose
  pty number was reused by someone's terminal is not the actuator;
- reports an actuator fault (device error 6) once per episode;
- on stop() sends the orderly stop (`0`, hold 0) for a clean stop of the system, and the
  fault pattern F otherwise (the device keeps F: its hold timer also ends in F).
"""
import collections
import os
import select
import stat
import threading
import time

from safedrive_haptics import protocol
import serial

STANDARD_BAUDS = (9600, 19200, 38400, 57600, 115200, 230400, 460800, 921600)
NO_ANSWER_FRAMES = 10       # frames after a connect with not one valid reply -> not our device


class SerialHapticLink:
    def __init__(self, port, baud=115200, heartbeat_hz=10.0, hold_ms=500, ack_timeout_s=0.2,
                 stall_timeout_s=0.5, backoff_min_s=0.1, backoff_max_s=2.0, log=None):
        if not port:
            raise ValueError('port is empty; expected a serial device path')
        if baud not in STANDARD_BAUDS:
            raise ValueError(f'baud {baud} is not one of {STANDARD_BAUDS}')
        if not 0 < heartbeat_hz <= 100:
            raise ValueError(f'heartbeat_hz {heartbeat_hz} not in (0, 100]')
        if not 1000.0 / heartbeat_hz < hold_ms <= protocol.MAX_HOLD_MS:
            raise ValueError(f'hold_ms {hold_ms} must exceed the heartbeat period '
                             f'({1000.0 / heartbeat_hz:.0f} ms) and be <= '
                             f'{protocol.MAX_HOLD_MS}')
        if not 0 < backoff_min_s <= backoff_max_s:
            raise ValueError(f'backoff {backoff_min_s}..{backoff_max_s} s: need 0 < min <= max')
        self.port, self.baud = port, int(baud)
        self.period_s = 1.0 / heartbeat_hz
        self.hold_ms = int(hold_ms)
        self.ack_timeout_s = float(ack_timeout_s)
        self.stall_timeout_s = float(stall_timeout_s)
        self.backoff_min_s, self.backoff_max_s = float(backoff_min_s), float(backoff_max_s)
        self._log = log or (lambda level, text: None)

        self._lock = threading.Lock()
        self._wanted = protocol.PATTERN_FAULT
        self._wanted_at = time.monotonic()
        self._stopping = False
        self._wake_r, self._wake_w = os.pipe()
        os.set_blocking(self._wake_r, False)
        os.set_blocking(self._wake_w, False)
        self._thread = threading.Thread(target=self._run, name='haptics-io', daemon=True)

        # Owned by the I/O thread.
        self._serial = None
        self._splitter = protocol.LineSplitter()
        self._seq = 0
        self._sent_pattern = None
        self._next_frame_at = 0.0
        self._pending = collections.OrderedDict()     # seq -> monotonic send time
        self._frames_since_open = 0
        self._replies_since_open = 0
        self._final_pattern = protocol.PATTERN_FAULT  # what stop() leaves on the device

        self.counters = collections.Counter()         # read through stats()
        self._state = {'connected': False, 'last_error': '', 'sent_pattern': '',
                       'last_rtt_ms': float('nan'), 'last_ack_at': None,
                       'actuator_fault': False}

    # ---- caller side ------------------------------------------------------------------
    def start(self):
        self._thread.start()
        return self

    def command(self, pattern):
        """Ask for `pattern` ('0'-'3' or 'F'); cheap, thread-safe, never blocks."""
        if pattern not in protocol.PATTERNS:
            raise ValueError(f'unknown pattern {pattern!r}')
        with self._lock:
            changed = pattern != self._wanted
            self._wanted, self._wanted_at = pattern, time.monotonic()
        if changed:
            self._wake()

    def stats(self):
        with self._lock:
            values = dict(self._state)
            values.update(self.counters)
        last_ack = values.pop('last_ack_at')
        values['last_ack_age_s'] = (time.monotonic() - last_ack) if last_ack else float('inf')
        for key in ('frames_sent', 'acks', 'missed_acks', 'device_errors', 'invalid_replies',
                    'unexpected_acks', 'connects', 'disconnects', 'open_failures',
                    'actuator_faults'):
            values.setdefault(key, 0)
        return values

    def stop(self, clean=False, timeout=2.0):
        """End the thread; the last frame is the orderly stop (`clean`) or F (best effort).

        clean=True only for a user's clean stop of the whole system: the device goes off.
        Any other stop leaves the fault pattern, which the device keeps for good.
        """
        self._final_pattern = protocol.PATTERN_OFF if clean else protocol.PATTERN_FAULT
        self._stopping = True
        self._wake()
        if self._thread.is_alive():
            self._thread.join(timeout)
        for fd in (self._wake_r, self._wake_w):
            try:
                os.close(fd)
            except OSError:
                pass

    # ---- I/O thread -------------------------------------------------------------------
    def _wake(self):
        try:
            os.write(self._wake_w, b'x')
        except (BlockingIOError, OSError):
            pass        # a wake-up is already pending, or we are closing

    def _run(self):
        backoff = self.backoff_min_s
        outage_logged = False
        while not self._stopping:
            if self._serial is None:
                try:
                    self._open()
                except (serial.SerialException, OSError) as error:
                    self._count('open_failures')
                    self._set_state(last_error=f'open: {error}')
                    if not outage_logged:
                        self._log('warn', f'cannot open {self.port}: {error}; retrying '
                                          f'(backoff up to {self.backoff_max_s:.1f} s)')
                        outage_logged = True
                    self._sleep(backoff)
                    backoff = min(backoff * 2, self.backoff_max_s)
                    continue
                backoff, outage_logged = self.backoff_min_s, False
            try:
                self._serve_once()
            except (serial.SerialException, OSError) as error:
                self._close(f'{type(error).__name__}: {error}')
                outage_logged = True        # _close logged it
                self._sleep(backoff)
            except Exception as error:      # a bug here must not end the only I/O thread
                self._close(f'unexpected {type(error).__name__}: {error}')
                outage_logged = True
                self._sleep(self.backoff_max_s)
        self._say_goodbye()

    def _open(self):
        mode = os.stat(self.port).st_mode       # follows a link; FileNotFoundError if dangling
        if not stat.S_ISCHR(mode):
            raise serial.SerialException(f'{self.port} is not a serial (character) device')
        port = serial.Serial(self.port, self.baud, timeout=0, write_timeout=0.5,
                             exclusive=True)
        try:
            if not os.isatty(port.fileno()):
                raise serial.SerialException(f'{self.port} is not a tty')
            port.reset_input_buffer()        # replies to an earlier session are stale
        except (serial.SerialException, OSError):
            port.close()
            raise
        self._serial = port
        self._frames_since_open = self._replies_since_open = 0
        self._splitter.clear()
        self._sent_pattern = None           # resend the current pattern right away
        self._count('connects')
        self._set_state(connected=True)
        self._log('info', f'connected to {self.port} at {self.baud} baud')

    def _close(self, reason):
        try:
            self._serial.close()
        except (serial.SerialException, OSError):
            pass
        self._serial = None
        # Frames in flight on a dead port will never be acked.
        self._count('missed_acks', len(self._pending))
        self._pending.clear()
        self._count('disconnects')
        self._set_state(connected=False, last_error=reason)
        self._log('warn', f'lost {self.port} ({reason}); reconnecting')

    def _sleep(self, seconds):
        """Wait out the backoff; only stop() ends it early (new commands wait for the port)."""
        deadline = time.monotonic() + seconds
        while not self._stopping:
            left = deadline - time.monotonic()
            if left <= 0:
                break
            select.select([self._wake_r], [], [], left)
            self._drain_wake()

    def _drain_wake(self):
        try:
            while os.read(self._wake_r, 256):
                pass
        except (BlockingIOError, OSError):
            pass

    def _wanted_pattern(self, now):
        with self._lock:
            pattern, at = self._wanted, self._wanted_at
        if now - at > self.stall_timeout_s:
            return protocol.PATTERN_FAULT       # the host stopped refreshing: fail safe
        return pattern

    def _serve_once(self):
        now = time.monotonic()
        pattern = self._wanted_pattern(now)
        if pattern != self._sent_pattern or now >= self._next_frame_at:
            self._send(pattern, now)
        self._expire_acks(now)
        timeout = max(0.0, min(self._next_frame_at, now + self.ack_timeout_s)
                      - time.monotonic())
        ready, _, _ = select.select([self._serial.fileno(), self._wake_r], [], [], timeout)
        if self._wake_r in ready:
            self._drain_wake()
        if self._serial.fileno() in ready:
            data = self._serial.read(self._serial.in_waiting or 1)
            if not data:
                raise serial.SerialException('port readable but returned no data (unplugged?)')
            overflows = self._splitter.overflows
            for line in self._splitter.feed(data):
                self._handle_reply(line)
            if self._splitter.overflows > overflows:
                self._count('invalid_replies', self._splitter.overflows - overflows)

    def _send(self, pattern, now):
        if self._frames_since_open >= NO_ANSWER_FRAMES and not self._replies_since_open:
            raise serial.SerialException(
                f'no valid reply to {self._frames_since_open} frames: not the actuator '
                '(a stale link to a pty someone else now uses?)')
        self._frames_since_open += 1
        seq = self._seq
        self._seq = (self._seq + 1) % protocol.SEQ_MODULO
        self._serial.write(protocol.encode_command(seq, pattern, self.hold_ms))
        self._pending[seq] = now
        self._sent_pattern = pattern
        self._next_frame_at = now + self.period_s
        self._count('frames_sent')
        self._set_state(sent_pattern=pattern)

    def _expire_acks(self, now):
        expired = [seq for seq, sent in self._pending.items() if now - sent > self.ack_timeout_s]
        for seq in expired:
            del self._pending[seq]
        if expired:
            self._count('missed_acks', len(expired))

    def _handle_reply(self, line):
        try:
            reply = protocol.parse_line(line)
        except protocol.ProtocolError:
            self._count('invalid_replies')
            return
        self._replies_since_open += 1
        if isinstance(reply, protocol.Ack):
            self._actuator_fault(False)
            sent = self._pending.pop(reply.seq, None)
            if sent is None:
                self._count('unexpected_acks')      # late (already counted missed) or stray
                return
            now = time.monotonic()
            self._count('acks')
            self._set_state(last_rtt_ms=(now - sent) * 1000.0, last_ack_at=now)
        elif isinstance(reply, protocol.DeviceError):
            self._pending.pop(reply.seq, None)
            self._count('device_errors')
            self._count(f'error_{protocol.ERROR_NAMES.get(reply.code, reply.code)}')
            self._set_state(last_error=f'device error {reply.code} '
                                       f'({protocol.ERROR_NAMES.get(reply.code, "unknown")})')
            if reply.code == protocol.ERR_ACTUATOR:
                self._actuator_fault(True)
        else:
            self._replies_since_open -= 1           # a command frame coming back: an echo
            self._count('invalid_replies')

    def _actuator_fault(self, active):
        """Log the start and the end of an actuator fault episode, once each."""
        with self._lock:
            changed = self._state['actuator_fault'] != active
            self._state['actuator_fault'] = active
        if changed and active:
            self._count('actuator_faults')
            self._log('error', f'{self.port}: the device reports an actuator fault (error '
                               f'{protocol.ERR_ACTUATOR}): it cannot vibrate')
        elif changed:
            self._log('info', f'{self.port}: actuator fault cleared (the device acks again)')

    def _say_goodbye(self):
        if self._serial is None:
            return
        pattern = self._final_pattern
        hold_ms = protocol.STOP_HOLD_MS if pattern == protocol.PATTERN_OFF else self.hold_ms
        try:
            self._serial.write(protocol.encode_command(self._seq, pattern, hold_ms))
            self._serial.flush()
        except (serial.SerialException, OSError):
            pass
        self._serial.close()
        self._serial = None
        self._set_state(connected=False)

    def _count(self, key, amount=1):
        with self._lock:
            self.counters[key] += amount

    def _set_state(self, **values):
        with self._lock:
            self._state.update(values)
