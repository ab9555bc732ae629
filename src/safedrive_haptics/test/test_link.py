# SPDX-License-Identifier: Apache-2.0
"""The serial link against the emulator over a real pty (separate process, no mocks)."""
import os
import time
import tty

import pytest

from safedrive_haptics.emulator_process import EmulatorProcess
from safedrive_haptics.link import SerialHapticLink

LEVEL_TIMEOUT_S = 10.0      # generous: the machine is shared


def wait_until(predicate, timeout=10.0, what='condition'):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return
        time.sleep(0.02)
    raise AssertionError(f'{what} not reached within {timeout} s')


class Refresher:
    """Calls link.command() every 20 ms like the node's timer does."""

    def __init__(self, link):
        self.link, self.pattern = link, '0'

    def hold(self, pattern, seconds):
        self.pattern = pattern
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.link.command(self.pattern)
            time.sleep(0.02)


@pytest.fixture
def link_path(tmp_path):
    return tmp_path / 'haptics.pty'


@pytest.fixture
def emulator(link_path):
    with EmulatorProcess(link_path, '--log-frames') as sim:
        yield sim


@pytest.fixture
def link(link_path):
    messages = []
    link = SerialHapticLink(str(link_path), heartbeat_hz=10.0, hold_ms=500,
                            backoff_max_s=0.5, log=lambda level, text: messages.append(text))
    link.messages = messages
    link.start()
    yield link
    link.stop()


def test_commands_reach_the_device_and_are_acked(emulator, link):
    refresher = Refresher(link)
    mark = emulator.mark()
    refresher.hold('2', 1.0)
    emulator.events('level', mark, timeout=LEVEL_TIMEOUT_S, where=lambda f: f['new'] == '2')
    wait_until(lambda: link.stats()['acks'] >= 5, what='5 acks')
    stats = link.stats()
    assert stats['connected'] and stats['missed_acks'] == 0 and stats['invalid_replies'] == 0
    assert stats['sent_pattern'] == '2'


def test_link_waits_for_a_port_that_appears_later(link_path, link):
    time.sleep(1.0)
    assert not link.stats()['connected'] and link.stats()['open_failures'] >= 2
    with EmulatorProcess(link_path) as sim:
        Refresher(link).hold('1', 0.5)
        sim.events('level', timeout=LEVEL_TIMEOUT_S, where=lambda f: f['new'] == '1')
        assert link.stats()['connected']
    assert sum('cannot open' in m for m in link.messages) == 1       # one line per outage


def test_port_closed_and_reopened_keeps_the_pattern(emulator, link):
    refresher = Refresher(link)
    refresher.hold('3', 0.5)
    emulator.events('level', timeout=LEVEL_TIMEOUT_S, where=lambda f: f['new'] == '3')
    acks_before = link.stats()['acks']
    mark = emulator.mark()
    emulator.send('close 1.0')
    emulator.events('closed', mark, timeout=5.0)
    refresher.hold('3', 0.5)
    assert not link.stats()['connected']
    emulator.events('port', mark, timeout=5.0)
    refresher.hold('3', 1.0)
    # The device came back silent (power cycle); the link sent level 3 again by itself.
    emulator.events('level', mark, timeout=LEVEL_TIMEOUT_S,
                    where=lambda f: f['new'] == '3' and f['old'] == '0')
    stats = link.stats()
    assert stats['connected'] and stats['connects'] == 2 and stats['disconnects'] == 1
    assert stats['acks'] > acks_before                           # counters survived


def test_garbage_and_partial_replies(emulator, link):
    refresher = Refresher(link)
    refresher.hold('1', 0.5)
    emulator.send('garbage')
    emulator.events('garbage', timeout=5.0)
    refresher.hold('1', 0.5)
    stats = link.stats()
    assert stats['invalid_replies'] >= 5 and stats['disconnects'] == 0
    emulator.send('split-acks on')
    acks = stats['acks']
    refresher.hold('2', 1.0)
    stats = link.stats()
    assert stats['acks'] >= acks + 5, 'acks written in two halves must be reassembled'
    assert stats['invalid_replies'] < 5 + 5 and stats['connected']


def test_dropped_acks_are_counted_as_missed(emulator, link):
    refresher = Refresher(link)
    refresher.hold('1', 0.5)
    emulator.send('drop-acks 1.0')
    emulator.events('ok', timeout=5.0)
    missed = link.stats()['missed_acks']
    refresher.hold('1', 1.0)
    assert link.stats()['missed_acks'] >= missed + 5
    emulator.send('drop-acks 0')
    acks = link.stats()['acks']
    refresher.hold('1', 1.0)
    assert link.stats()['acks'] >= acks + 5


def test_device_errors_are_counted_by_code(emulator, link):
    refresher = Refresher(link)
    emulator.send('actuator-fault on')
    refresher.hold('2', 1.0)
    stats = link.stats()
    assert stats['error_actuator'] >= 5 and stats['device_errors'] == stats['error_actuator']
    assert 'actuator' in stats['last_error']


def test_heartbeat_rate_and_stall_guard(emulator, link):
    refresher = Refresher(link)
    refresher.hold('1', 0.5)
    mark = emulator.mark()
    refresher.hold('1', 2.0)
    times = [float(f['t_mono']) for f in emulator.events('frame', mark)]
    span = times[-1] - times[0]
    rate = (len(times) - 1) / span
    gaps = [b - a for a, b in zip(times, times[1:])]
    assert 7.0 < rate < 13.0, f'heartbeat {rate:.1f} Hz, expected about 10'
    assert max(gaps) < 0.5, 'a gap longer than hold_ms lets the device stop'
    # Stop refreshing: the link must fall back to the fault pattern by itself.
    mark = emulator.mark()
    emulator.events('level', mark, timeout=LEVEL_TIMEOUT_S, where=lambda f: f['new'] == 'F')


def test_clean_stop_switches_the_device_off_for_good(emulator, link):
    Refresher(link).hold('3', 0.5)
    mark = emulator.mark()
    link.stop(clean=True)
    change = emulator.events('level', mark, timeout=5.0)[0]
    assert change['new'] == '0' and change['reason'] == 'stop'
    time.sleep(1.0)                                  # twice hold_ms: no timer runs out
    assert emulator.events('level', mark) == [change]


def test_any_other_stop_leaves_the_fault_pattern(emulator, link):
    Refresher(link).hold('2', 0.5)
    mark = emulator.mark()
    link.stop()
    change = emulator.events('level', mark, timeout=5.0)[0]
    assert (change['old'], change['new'], change['reason']) == ('2', 'F', 'command')
    time.sleep(1.0)                                  # the hold runs out into F again
    assert emulator.events('level', mark) == [change]


def test_a_port_that_is_not_a_tty_is_refused(link_path, link):
    link_path.write_text('not a device\n')
    wait_until(lambda: 'not a serial (character) device' in link.stats()['last_error'],
               what='the regular file to be refused')
    assert not link.stats()['connected'] and link.stats()['connects'] == 0
    assert link_path.read_text() == 'not a device\n'          # nothing written into it


def test_a_pty_where_nothing_answers_is_dropped(link_path, link):
    """A stale link to a pty number someone else got later: that is not the actuator."""
    master, slave = os.openpty()
    tty.setraw(slave)
    os.symlink(os.ttyname(slave), link_path)
    try:
        wait_until(lambda: link.stats()['disconnects'] >= 1, timeout=10.0,
                   what='the silent pty to be dropped')
        assert 'no valid reply to 10 frames' in link.stats()['last_error']
        assert any('not the actuator' in m for m in link.messages)
        written = os.read(master, 4096)
        assert written.count(b'$SDH,') <= 12, written     # it did not keep talking
    finally:
        os.close(master)
        os.close(slave)
