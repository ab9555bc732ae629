# SPDX-License-Identifier: Apache-2.0
"""The node in its own process, the emulator on a real pty, rclpy in this process."""
import os
import signal
import threading
import time

from diagnostic_msgs.msg import DiagnosticArray
import pytest
from rclpy.qos import DurabilityPolicy, ReliabilityPolicy
from rclpy.qos_event import SubscriptionEventCallbacks
from safedrive_common.qos import DANGER_QOS, EBA_DEADLINE_S, eba_request_qos
from safedrive_common.testing import ManagedProcess, RosPeer, venv_script
from safedrive_haptics.emulator_process import EmulatorProcess
from safedrive_msgs.msg import Danger, EbaRequest

TIMEOUT_S = 10.0            # generous: 2 cores shared by many
# Our own namespace: other tests on this machine may share the DDS domain by chance.
NAMESPACE = f'/haptics_node_{os.getpid()}'


class Graph(RosPeer):
    """This test's ROS side: a danger publisher and the node's outputs, spun in a thread."""

    def __init__(self, port):
        super().__init__('haptics_test', TIMEOUT_S)
        self.port = port                # diagnostics of this node's device only
        self.publisher = self.node.create_publisher(Danger, f'{NAMESPACE}/danger', DANGER_QOS)
        self.eba = []
        self.diagnostics = []
        self.deadlines_missed = []
        self.node.create_subscription(
            EbaRequest, f'{NAMESPACE}/eba/request', self.eba.append, eba_request_qos(),
            event_callbacks=SubscriptionEventCallbacks(deadline=self.deadlines_missed.append))
        self.node.create_subscription(DiagnosticArray, '/diagnostics', self._on_diagnostics, 10)
        self.stamp = 0

    def _on_diagnostics(self, array):
        if array.status and array.status[0].hardware_id == self.port:   # ours, not another's
            self.diagnostics.append(array)

    def publish(self, danger, seconds, rate_hz=20.0, valid=True, track=5):
        period, end = 1.0 / rate_hz, time.monotonic() + seconds
        while time.monotonic() < end:
            self.stamp += 1
            msg = Danger(valid=valid, max_danger=danger, max_danger_track_id=track,
                         invalid_reason='' if valid else 'tracks stale')
            msg.header.stamp.sec, msg.header.frame_id = self.stamp, 'camera'
            self.publisher.publish(msg)
            time.sleep(period)

    def latest_diagnostics(self, since=0):
        deadline = time.monotonic() + TIMEOUT_S
        while len(self.diagnostics) <= since and time.monotonic() < deadline:
            time.sleep(0.05)
        status = self.diagnostics[-1].status[0]
        return {kv.key: kv.value for kv in status.values}, status


@pytest.fixture(scope='module')
def system(tmp_path_factory):
    link = tmp_path_factory.mktemp('haptics') / 'haptics.pty'
    node = ManagedProcess([venv_script('safedrive-haptics'), '--ros-args',
                           '-r', f'__ns:={NAMESPACE}', '-p', f'port:={link}',
                           '-p', 'min_on_time_s:=[0.2, 0.2, 0.2]',
                           '-p', 'diagnostics_period_s:=0.5', '-p', 'reconnect_max_s:=0.5'],
                          name='haptics')
    with node:
        # The demo order reversed on purpose: the node must wait for the port, not exit.
        node.wait_for_line('cannot open', timeout=30.0)
        with EmulatorProcess(link, '--log-frames') as sim:
            node.wait_for_line('connected to', timeout=TIMEOUT_S)
            graph = Graph(str(link))
            try:
                # Until the first danger frame arrives the node sends the fault pattern.
                deadline = time.monotonic() + 30.0
                while sim.current_pattern() != '0' and time.monotonic() < deadline:
                    graph.publish(0.0, 0.2)
                assert sim.current_pattern() == '0', sim.output()
                yield node, sim, graph
            finally:
                graph.close()


def expect_pattern(sim, pattern, since):
    sim.events('level', since, timeout=TIMEOUT_S, where=lambda f: f['new'] == pattern)


def test_node_waited_for_the_port_and_logged_it_once(system):
    node, _, _ = system
    assert node.process.poll() is None
    assert sum('cannot open' in line for line in node.lines) == 1


@pytest.mark.parametrize('danger, pattern', [
    (6.99, '0'), (7.0, '1'), (7.99, '1'), (8.0, '2'), (9.0, '3'), (9.99, '3'), (10.0, '3')])
def test_level_boundaries(system, danger, pattern):
    _, sim, graph = system
    graph.publish(0.0, 0.4)
    graph.publish(danger, 0.6)
    assert sim.current_pattern() == pattern, sim.output()[-2000:]


def test_one_quiet_frame_does_not_cut_a_warning(system):
    _, sim, graph = system
    graph.publish(9.5, 0.5)
    mark = sim.mark()
    graph.publish(0.0, 0.05)                     # one frame: shorter than min_on_time_s
    graph.publish(9.5, 0.5)
    assert sim.events('level', mark) == [], 'level 3 flickered off'
    graph.publish(0.0, 0.6)                      # longer than min_on_time_s: it ends
    assert sim.current_pattern() == '0'


def test_brake_request_only_at_ten_and_republished_as_a_state(system):
    _, _, graph = system
    graph.publish(0.0, 0.3)
    graph.eba.clear()
    graph.publish(9.99, 0.5)
    assert graph.eba and not any(m.active for m in graph.eba)     # republished, inactive
    first_stamp = graph.stamp + 1
    mark = len(graph.eba)
    graph.publish(10.0, 1.0, track=42)
    active = [m for m in graph.eba[mark:] if m.active]
    graph.publish(0.0, 0.5)
    # The state is sent again at eba_rate_hz (10 Hz) with the stamp of the frame that set it.
    assert len(active) >= 5, f'{len(active)} active requests in 1 s'
    assert {(m.track_id, m.danger, m.header.stamp.sec, m.header.frame_id)
            for m in active} == {(42, 10.0, first_stamp, 'camera')}
    after = graph.eba[mark + len(active):]
    assert after and not after[-1].active and after[-1].track_id == 42


def test_eba_request_is_latched_and_offers_a_deadline(system):
    """A late subscriber learns an active request at once; the QoS is a state's QoS."""
    _, _, graph = system
    publishers = graph.node.get_publishers_info_by_topic(f'{NAMESPACE}/eba/request')
    assert len(publishers) == 1
    qos = publishers[0].qos_profile
    assert qos.durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert qos.reliability == ReliabilityPolicy.RELIABLE
    assert 0 < qos.deadline.nanoseconds <= EBA_DEADLINE_S * 1e9
    flood = threading.Thread(target=graph.publish, args=(10.0, 2.0), kwargs={'track': 9})
    flood.start()
    try:
        time.sleep(0.8)
        late = []
        graph.node.create_subscription(EbaRequest, f'{NAMESPACE}/eba/request', late.append,
                                       eba_request_qos())
        graph.wait_until(lambda: late, 'the late subscriber to get the state')
        assert late[0].active and late[0].track_id == 9
    finally:
        flood.join()
    graph.publish(0.0, 0.5)


def test_actuator_fault_is_an_error_logged_once_per_episode(system):
    node, sim, graph = system
    graph.publish(7.5, 0.5)
    publisher = threading.Thread(target=graph.publish, args=(7.5, 6.0))
    publisher.start()            # keeps the watchdog quiet while diagnostics are awaited
    try:
        log_mark = len(node.lines)
        sim.send('actuator-fault on')
        time.sleep(2.0)
        values, status = graph.latest_diagnostics(len(graph.diagnostics))
        assert status.level == status.ERROR and 'actuator' in status.message, status
        assert values['actuator_fault'] == 'True'
        faults = [line for line in node.lines[log_mark:]
                  if 'reports an actuator fault' in line]
        assert len(faults) == 1 and 'ERROR' in faults[0], node.lines[log_mark:]
        sim.send('actuator-fault off')
        time.sleep(1.0)
        values, status = graph.latest_diagnostics(len(graph.diagnostics))
        assert status.level == status.OK and values['actuator_fault'] == 'False', status
        assert sum('actuator fault cleared' in line for line in node.lines[log_mark:]) == 1
        assert int(values['actuator_faults']) == 1
    finally:
        publisher.join()


def test_watchdog_on_stale_danger(system):
    node, sim, graph = system
    graph.publish(8.0, 0.5)
    mark, log_mark = sim.mark(), len(node.lines)
    expect_pattern(sim, 'F', mark)               # nothing published any more
    time.sleep(1.0)
    assert sum('danger stale' in line for line in node.lines[log_mark:]) == 1
    mark = sim.mark()
    graph.publish(8.0, 0.5)
    expect_pattern(sim, '2', mark)
    node.wait_for_line('fault cleared')


def test_watchdog_on_invalid_danger(system):
    node, sim, graph = system
    graph.publish(8.0, 0.5)
    mark, log_mark = sim.mark(), len(node.lines)
    graph.publish(8.0, 1.0, valid=False)
    expect_pattern(sim, 'F', mark)
    assert sum('marked invalid' in line for line in node.lines[log_mark:]) == 1
    assert 'tracks stale' in next(line for line in node.lines[log_mark:]
                                  if 'marked invalid' in line)
    mark = sim.mark()
    graph.publish(8.0, 0.5)
    expect_pattern(sim, '2', mark)


def test_port_closed_and_reopened_mid_run(system):
    node, sim, graph = system
    graph.publish(9.5, 0.5)
    acks_before = int(graph.latest_diagnostics(len(graph.diagnostics))[0]['acks'])
    mark = sim.mark()
    publisher = threading.Thread(target=graph.publish, args=(9.5, 6.0))
    publisher.start()
    sim.send('close 1.0')
    sim.events('port', mark, timeout=TIMEOUT_S)
    # After the new pty appears the node reconnects and sends level 3 again unasked.
    sim.events('level', mark, timeout=TIMEOUT_S,
               where=lambda f: f['old'] == '0' and f['new'] == '3')
    time.sleep(0.5)
    values, status = graph.latest_diagnostics(len(graph.diagnostics))
    publisher.join()
    assert node.process.poll() is None
    assert values['connected'] == 'True' and int(values['connects']) >= 2
    assert int(values['acks']) > acks_before and values['sent_pattern'] == '3'
    assert status.level == status.OK


def test_garbage_from_the_device_is_rejected(system):
    node, sim, graph = system
    graph.publish(7.5, 0.5)
    before = int(graph.latest_diagnostics(len(graph.diagnostics))[0]['invalid_replies'])
    sim.send('garbage')
    sim.events('garbage', timeout=TIMEOUT_S)
    graph.publish(7.5, 1.0)
    assert sim.current_pattern() == '1'
    values, _ = graph.latest_diagnostics(len(graph.diagnostics))
    assert int(values['invalid_replies']) >= before + 5
    assert values['connected'] == 'True' and node.process.poll() is None


def test_heartbeat_keeps_its_rate_while_danger_floods(system):
    _, sim, graph = system
    graph.publish(8.0, 0.5)
    mark = sim.mark()
    graph.publish(8.0, 3.0, rate_hz=100.0)
    frames = sim.events('frame', mark)
    times = [float(f['t_mono']) for f in frames]
    rate = (len(times) - 1) / (times[-1] - times[0])
    assert 7.0 < rate < 13.0, f'{rate:.1f} frames/s while danger floods at 100 Hz'
    assert max(b - a for a, b in zip(times, times[1:])) < 0.5
    assert {f['pattern'] for f in frames} == {'2'}


def test_device_falls_to_fault_and_consumers_see_a_dead_publisher_when_the_host_dies(system):
    node, sim, graph = system
    graph.publish(10.5, 0.5)
    mark, missed = sim.mark(), len(graph.deadlines_missed)
    os.killpg(node.process.pid, signal.SIGKILL)
    change = sim.events('level', mark, timeout=TIMEOUT_S)[0]
    assert (change['old'], change['new'], change['reason']) == ('3', 'F', 'hold_expired')
    # No withdrawal could be sent: the brake consumer learns it from the missed deadline.
    graph.wait_until(lambda: len(graph.deadlines_missed) > missed, 'a missed deadline')
    assert graph.eba[-1].active


def test_bad_parameter_stops_the_node_with_a_clear_message():
    with ManagedProcess([venv_script('safedrive-haptics'), '--ros-args',
                         '-p', 'port:=/nonexistent', '-p', 'baud:=1234']) as node:
        assert node.process.wait(30) == 2
        assert 'parameter baud=1234' in node.output()
