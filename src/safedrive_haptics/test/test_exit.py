# SPDX-License-Identifier: Apache-2.0
"""How the node starts and stops, over real DDS and a real pty: fault pattern until the
first valid frame, a clean stop (SIGINT) switches the device off, any other stop leaves
it in F; the brake request is withdrawn on either; the watchdog runs on a steady clock."""
import os
import signal
import time

import pytest
from rosgraph_msgs.msg import Clock
from safedrive_common.qos import DANGER_QOS, eba_request_qos
from safedrive_common.testing import ManagedProcess, RosPeer, venv_script
from safedrive_haptics.emulator_process import EmulatorProcess
from safedrive_msgs.msg import Danger, EbaRequest

TIMEOUT_S = 10.0
# Our own namespace: other tests on this machine may share the DDS domain by chance.
NAMESPACE = f'/haptics_exit_{os.getpid()}'


@pytest.fixture(scope='module')
def sim(tmp_path_factory):
    link = tmp_path_factory.mktemp('haptics') / 'haptics.pty'
    with EmulatorProcess(link, '--log-frames') as emulator:
        emulator.link = link
        yield emulator


@pytest.fixture(scope='module')
def peer():
    peer = RosPeer('haptics_exit_test', TIMEOUT_S)
    peer.danger = peer.node.create_publisher(Danger, f'{NAMESPACE}/danger', DANGER_QOS)
    peer.clock = peer.node.create_publisher(Clock, '/clock', 10)
    peer.eba = []
    peer.node.create_subscription(EbaRequest, f'{NAMESPACE}/eba/request', peer.eba.append,
                                  eba_request_qos())
    yield peer
    peer.close()


def publish(peer, danger, seconds, rate_hz=20.0):
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        peer.danger.publish(Danger(valid=True, max_danger=danger, max_danger_track_id=4))
        time.sleep(1.0 / rate_hz)


def start_node(sim, *parameters):
    node = ManagedProcess([venv_script('safedrive-haptics'), '--ros-args',
                           '-r', f'__ns:={NAMESPACE}', '-p', f'port:={sim.link}',
                           '-p', 'min_on_time_s:=[0.0, 0.0, 0.0]', *parameters],
                          name='haptics')
    node.__enter__()
    try:
        node.wait_for_line('connected to', timeout=30.0)
    except BaseException:
        node.stop()
        raise
    return node


def level_changes(sim, since):
    return [(f['old'], f['new'], f['reason']) for f in sim.events('level', since)]


def wait_for_pattern(sim, pattern, since):
    return sim.events('level', since, timeout=TIMEOUT_S, where=lambda f: f['new'] == pattern)


def brake_on(peer, sim, node):
    peer.wait_connected([peer.danger])
    mark = sim.mark()
    publish(peer, 10.5, 0.6)
    wait_for_pattern(sim, '3', mark)
    peer.wait_until(lambda: peer.eba and peer.eba[-1].active, 'an active brake request')


def test_start_up_sends_the_fault_pattern_and_a_clean_stop_switches_off(sim, peer):
    mark = sim.mark()
    node = start_node(sim)
    try:
        time.sleep(1.0)                           # connected, no danger frame yet
        frames = sim.events('frame', mark)
        assert len(frames) >= 5 and {f['pattern'] for f in frames} == {'F'}, frames
        assert node.wait_for_line('no danger frame yet')
        brake_on(peer, sim, node)
        withdrawn = len(peer.eba)
        mark = sim.mark()
        os.killpg(node.process.pid, signal.SIGINT)
        assert node.process.wait(TIMEOUT_S) == 0
    finally:
        node.stop()
    assert level_changes(sim, mark)[-1] == ('3', '0', 'stop'), node.output()[-2000:]
    peer.wait_until(lambda: any(not m.active for m in peer.eba[withdrawn:]),
                    'the withdrawal of the brake request')
    time.sleep(1.0)                               # twice hold_ms: off for good
    assert level_changes(sim, mark)[-1] == ('3', '0', 'stop')


def test_any_other_stop_withdraws_the_brake_and_leaves_the_fault_pattern(sim, peer):
    node = start_node(sim)
    try:
        brake_on(peer, sim, node)
        withdrawn = len(peer.eba)
        mark = sim.mark()
        os.killpg(node.process.pid, signal.SIGTERM)   # e.g. the launcher: a sibling died
        assert node.process.wait(TIMEOUT_S) == 128 + signal.SIGTERM
    finally:
        node.stop()
    assert level_changes(sim, mark)[0] == ('3', 'F', 'command'), node.output()[-2000:]
    assert 'not a clean stop' in node.output()
    after = peer.wait_until(lambda: [m for m in peer.eba[withdrawn:] if not m.active],
                            'the withdrawal of the brake request')
    assert after[0].track_id == 4
    time.sleep(1.0)                               # the hold runs out: still F
    assert level_changes(sim, mark) == [('3', 'F', 'command')]


def test_watchdog_runs_on_a_steady_clock_with_a_stopped_sim_clock(sim, peer):
    node = start_node(sim, '-p', 'use_sim_time:=true')
    try:
        peer.wait_connected([peer.danger])
        stopped = Clock()
        stopped.clock.sec = 1000                  # one /clock message, then none
        peer.clock.publish(stopped)
        mark, log_mark = sim.mark(), len(node.lines)
        publish(peer, 8.0, 0.6)
        last_danger = time.monotonic()
        wait_for_pattern(sim, '2', mark)
        fault = wait_for_pattern(sim, 'F', mark)[-1]
        stale = node.wait_for_line('danger stale', timeout=TIMEOUT_S)
    finally:
        node.stop()
    # The watchdog (0.3 s), not the link's stall guard (0.5 s), found the data stale.
    assert 'since the last danger frame' in stale
    assert not any('danger stale' in line for line in node.lines[:log_mark])
    print(f'fault pattern {float(fault["t_mono"]) - last_danger:.3f} s after the last danger')
