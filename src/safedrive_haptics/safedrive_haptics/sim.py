# SPDX-License-Identifier: Apache-2.0
"""safedrive-haptics-sim: the haptic actuator emulated on a pseudo-terminal.

Opens a pty, speaks the device side of the SDH protocol (device.py) and prints one line
per event on stdout, `SIM <event> key=value ...`, for people and tests alike:

    SIM port path=/dev/pts/7 link=out/haptics.pty
    SIM level t_mono=1234.567890 time=2026-12-14T04:00:00.123Z seq=17 old=0 new=2 reason=command
    SIM frame t_mono=... seq=18 pattern=2 hold_ms=500        (with --log-frames)
    SIM reject t_mono=... text=<the line as received, repr, always last>
    SIM closed / SIM garbage / SIM quit

t_mono is time.monotonic() (CLOCK_MONOTONIC, shared by all processes of the machine).
Misbehaviour, from the command line or as lines on stdin while running:
    drop-acks <fraction>      do not answer that fraction of the commands
    garbage                   send a burst of invalid and truncated lines
    close <seconds>           close the port (unplug), reopen a new pty after <seconds>
    actuator-fault on|off     refuse commands with error 6 (actuator) instead of acking
    split-acks on|off         write every reply in two halves, 5 ms apart
    quit
"""
import argparse
import datetime
import os
import random
import select
import signal
import sys
import time
import tty

from safedrive_haptics import protocol
from safedrive_haptics.device import HapticDevice

GARBAGE = (
    b'\x00\xff\xfe binary noise\r\n',
    b'$SDA,1,12*00\r\n',                              # wrong checksum
    b'$SDA,1,\r\n',                                   # truncated frame
    b'#' * 150 + b'\r\n',                             # longer than any frame
    protocol.encode_error(None, 99)[:-2] + b'Z\r\n',  # checksum not hex
)


def _stamp():
    now = datetime.datetime.now(datetime.timezone.utc)
    return now.strftime('%Y-%m-%dT%H:%M:%S.') + f'{now.microsecond // 1000:03d}Z'


def _on_off(word):
    if word not in ('on', 'off'):
        raise ValueError(f'expected on or off, got {word!r}')
    return word == 'on'


def parse_sim_line(line):
    """'SIM level a=1 b=x' -> ('level', {'a': '1', 'b': 'x'}); None for other lines."""
    if not line.startswith('SIM '):
        return None
    event, _, rest = line[4:].partition(' ')
    rest, _, text = rest.partition('text=')
    fields = dict(item.split('=', 1) for item in rest.split() if '=' in item)
    if text:
        fields['text'] = text
    return event, fields


def say(event, **fields):
    text = ' '.join(f'{key}={value}' for key, value in fields.items())
    print(f'SIM {event} {text}'.rstrip(), flush=True)


class LinkError(RuntimeError):
    """The --link path holds something that is not a stale link of an emulator."""


def check_link_path(link):
    """Refuse to replace anything at `link` but a dangling symlink into /dev/pts.

    Such a link is what an emulator killed by SIGKILL leaves behind (its pty is gone);
    a link to a live pty may belong to a running emulator, and anything else (a file,
    a folder, another link) is somebody's data.
    """
    if not os.path.lexists(link):
        return
    if not os.path.islink(link):
        raise LinkError(f'--link {link}: exists and is not a symlink; refusing to replace it')
    target = os.readlink(link)
    if not target.startswith('/dev/pts/'):
        raise LinkError(f'--link {link}: a symlink to {target}, not to a pty; '
                        'refusing to replace it')
    if os.path.exists(link):
        raise LinkError(f'--link {link}: points to the live pty {target} (another emulator '
                        'running?); refusing to replace it')


class PtyPort:
    """A pty whose slave side the host opens; --link makes a stable path to it."""

    def __init__(self, link=None):
        self.link = link
        self.master = self.slave = None
        self.path = None
        self.linked = False         # True while the link at self.link is ours

    def open(self):
        self.master, self.slave = os.openpty()
        # Raw: no echo of our replies, no CR/LF translation, before the host even opens it.
        # Keeping our slave fd open also keeps master reads from failing between hosts.
        tty.setraw(self.slave)
        os.set_blocking(self.master, False)
        path = self.path = os.ttyname(self.slave)
        if self.link:
            try:
                check_link_path(self.link)
            except LinkError:
                self.close()
                raise
            temporary = f'{self.link}.tmp{os.getpid()}'
            os.makedirs(os.path.dirname(os.path.abspath(self.link)), exist_ok=True)
            if os.path.lexists(temporary):
                os.unlink(temporary)
            os.symlink(path, temporary)
            os.replace(temporary, self.link)       # atomic: the link never dangles half-made
            self.linked = True
        say('port', path=path, link=self.link or '')
        return path

    def close(self):
        if self.master is None:
            return
        os.close(self.master)
        os.close(self.slave)
        self.master = self.slave = None
        # Like a USB device node disappearing; only our own link, never what replaced it.
        if self.linked and os.path.islink(self.link) and os.readlink(self.link) == self.path:
            os.unlink(self.link)
        self.linked = False

    def write(self, data):
        try:
            os.write(self.master, data)
        except (BlockingIOError, OSError):
            pass                                   # host not reading: the reply is lost


class Emulator:
    def __init__(self, port, drop_acks=0.0, log_frames=False, seed=0):
        self.port = port
        self.device = HapticDevice()
        self.drop_acks = drop_acks
        self.log_frames = log_frames
        self.actuator_fault = False
        self.split_acks = False
        self.random = random.Random(seed)
        self.splitter = protocol.LineSplitter()
        self.reopen_at = None
        self.running = True
        self.control_fd = sys.stdin.fileno() if sys.stdin is not None else None
        self._control_text = b''

    def run(self):
        self.port.open()
        while self.running:
            now = time.monotonic()
            if self.reopen_at is not None and now >= self.reopen_at:
                self.reopen_at = None
                self.device.reset()
                self.splitter.clear()
                try:
                    self.port.open()
                except LinkError as error:
                    say('error', reason=repr(str(error)))
                    self.running = False
            if self.port.master is not None:       # unplugged: no power, no timers
                self._report(self.device.tick(now), now)
            inputs = [self.control_fd] if self.control_fd is not None else []
            if self.port.master is not None:
                inputs.append(self.port.master)
            wait = 0.01 if self.device.hold_until or self.reopen_at else 0.1
            ready, _, _ = select.select(inputs, [], [], wait)
            if self.control_fd is not None and self.control_fd in ready:
                self._read_control()
            if self.port.master is not None and self.port.master in ready:
                self._receive()
        self.port.close()

    def _receive(self):
        try:
            data = os.read(self.port.master, 4096)
        except BlockingIOError:
            return
        except OSError:
            return          # no host has the slave open (our own fd keeps this rare)
        now = time.monotonic()
        for line in self.splitter.feed(data):
            self._on_line(line, now)

    def _on_line(self, line, now):
        reply, change = self.device.on_line(line, now)
        if reply.startswith(b'$SDE'):
            say('reject', t_mono=f'{now:.6f}', text=repr(line.decode('ascii', 'replace')))
        else:
            frame = protocol.parse_line(line)
            if self.log_frames:
                say('frame', t_mono=f'{now:.6f}', seq=frame.seq, pattern=frame.pattern,
                    hold_ms=frame.hold_ms)
            if self.actuator_fault:
                reply = protocol.encode_error(frame.seq, protocol.ERR_ACTUATOR)
            elif self.random.random() < self.drop_acks:
                reply = None
        self._report(change, now)
        if reply and self.split_acks:
            half = len(reply) // 2
            self.port.write(reply[:half])
            time.sleep(0.005)           # the host sees a partial line first
            self.port.write(reply[half:])
        elif reply:
            self.port.write(reply)

    def _report(self, change, now):
        if change is not None:
            say('level', t_mono=f'{now:.6f}', time=_stamp(),
                seq='' if change.seq is None else change.seq, old=change.old, new=change.new,
                reason=change.reason.replace(' ', '_'))

    def _read_control(self):
        try:
            data = os.read(self.control_fd, 1024)
        except OSError:
            data = b''                  # e.g. a background job on a terminal (EIO)
        if not data:
            self.control_fd = None      # end of input: keep running without control
            return
        self._control_text += data
        *lines, self._control_text = self._control_text.split(b'\n')
        for line in lines:
            self._control(line.decode('utf-8', 'replace'))

    def _control(self, text):
        words = text.split()
        if not words:
            return
        try:
            if words[0] == 'drop-acks':
                self.drop_acks = float(words[1])
            elif words[0] == 'garbage':
                for chunk in GARBAGE:
                    self.port.write(chunk)
                say('garbage', lines=len(GARBAGE))
            elif words[0] == 'close':
                delay = float(words[1])
                self.port.close()
                self.reopen_at = time.monotonic() + delay
                say('closed', reopen_in_s=words[1])
            elif words[0] == 'actuator-fault':
                self.actuator_fault = _on_off(words[1])
            elif words[0] == 'split-acks':
                self.split_acks = _on_off(words[1])
            elif words[0] == 'quit':
                self.running = False
            else:
                raise ValueError('unknown command')
            say('ok', command=words[0])
        except (IndexError, ValueError) as error:
            say('error', command=repr(text.strip()), reason=repr(str(error)))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--link', help='also make a symlink at this path to the pty; only a '
                        'dangling link into /dev/pts (left by a killed emulator) is replaced')
    parser.add_argument('--drop-acks', type=float, default=0.0, metavar='FRACTION',
                        help='fraction of commands left unanswered (default 0)')
    parser.add_argument('--log-frames', action='store_true', help='print every frame')
    parser.add_argument('--seed', type=int, default=0, help='seed of --drop-acks')
    args = parser.parse_args(argv)
    emulator = Emulator(PtyPort(args.link), args.drop_acks, args.log_frames, args.seed)
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(0))
    # A shell without job control starts `sim &` with SIGINT ignored; Ctrl-C/kill -INT
    # must still end it (and remove the link).
    signal.signal(signal.SIGINT, signal.default_int_handler)
    # Started with & from a shell, reading the terminal would stop us; get EIO instead.
    signal.signal(signal.SIGTTIN, signal.SIG_IGN)
    try:
        emulator.run()
    except KeyboardInterrupt:
        pass
    except LinkError as error:
        print(f'safedrive-haptics-sim: {error}', file=sys.stderr, flush=True)
        return 2
    finally:
        emulator.port.close()
        say('quit')
    return 0


if __name__ == '__main__':
    sys.exit(main())
