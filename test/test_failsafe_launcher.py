# SPDX-License-Identifier: Apache-2.0
"""The safety chain under the launcher, over real DDS and a real pty: a dying node never
leaves the haptic device off. A stand-in danger source (a real ROS process) feeds the
real haptics node; the emulator is the device.

- respawn: the source is killed and restarted; the device shows F until data flows again;
- no respawn: the launcher stops the rest with SIGTERM; the device stays in F, and the
  exit code says which node was killed by which signal;
- SIGKILL of the launcher: the children die with it, the device is left in F;
- Ctrl-C of the launcher (the user's clean stop): the device is switched off for good.
"""
import json
import os
import re
import signal
import sys
import textwrap
import time

from safedrive_common.testing import ManagedProcess, venv_script
from safedrive_haptics.emulator_process import EmulatorProcess

TIMEOUT_S = 15.0        # generous: 2 cores shared by many
# Our own namespace: other tests on this machine may share the DDS domain by chance.
NAMESPACE = f'/failsafe_{os.getpid()}'
SOURCE = textwrap.dedent("""
    import sys
    from rclpy.node import Node
    from safedrive_common.node_main import run_node
    from safedrive_common.qos import DANGER_QOS
    from safedrive_msgs.msg import Danger

    class Source(Node):
        def __init__(self):
            super().__init__('danger_source')
            out = self.create_publisher(Danger, 'danger', DANGER_QOS)
            self.create_timer(0.05, lambda: out.publish(Danger(valid=True, max_danger=0.0)))

    sys.exit(run_node(Source))
""")


def write_graph(tmp_path, link, respawn):
    graph = tmp_path / 'graph.yaml'
    graph.write_text(textwrap.dedent(f"""
        processes:
          - name: source
            command: {json.dumps([sys.executable, '-c', SOURCE, '--ros-args', '-r',
                                  f'__ns:={NAMESPACE}'])}
            respawn: {'true' if respawn else 'false'}
            respawn_delay: 1.0
          - name: haptics
            node: safedrive-haptics
            parameters: {{port: '{link}', min_on_time_s: [0.0, 0.0, 0.0]}}
            remappings: {{__ns: '{NAMESPACE}'}}
        """))
    return graph


class Rig:
    def __init__(self, tmp_path, respawn):
        self.link = tmp_path / 'haptics.pty'
        self.sim = EmulatorProcess(self.link, '--log-frames')
        self.launch = ManagedProcess([venv_script('safedrive-launch'),
                                      write_graph(tmp_path, self.link, respawn)])

    def __enter__(self):
        self.sim.__enter__()
        try:
            self.launch.__enter__()
            self.launch.wait_for_line('processes started', timeout=TIMEOUT_S)
            # Data flows: the device left the start-up fault pattern for "no danger".
            self.sim.events('level', timeout=30.0, where=lambda f: f['new'] == '0')
        except BaseException:
            self.__exit__(None, None, None)     # never leave a graph running behind
            raise
        return self

    def __exit__(self, *exc):
        self.launch.stop()
        self.sim.__exit__(*exc)

    def pid(self, name, respawned=False):
        word = 'respawned' if respawned else 'started'
        pids = [int(m.group(1)) for m in
                (re.search(rf'\[launch\] {word} {name} \(pid (\d+)\)', x)
                 for x in self.launch.lines) if m]
        return pids[-1]

    def levels(self, since):
        return [(f['old'], f['new'], f['reason']) for f in self.sim.events('level', since)]


def alive(pid):
    try:
        with open(f'/proc/{pid}/status') as status:
            return 'zombie' not in status.read()
    except FileNotFoundError:
        return False


def wait_until(predicate, what, timeout=TIMEOUT_S):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return
        time.sleep(0.05)
    raise AssertionError(f'{what} not within {timeout} s')


def test_a_respawned_node_keeps_the_device_in_fault_until_data_flows_then_ctrl_c(tmp_path):
    with Rig(tmp_path, respawn=True) as rig:
        haptics = rig.pid('haptics')
        mark = rig.sim.mark()
        killed_at = time.monotonic()
        os.kill(rig.pid('source'), signal.SIGKILL)
        rig.launch.wait_for_line('source was killed by signal 9 (SIGKILL): respawning in 1 s')
        rig.launch.wait_for_line('respawned source', timeout=TIMEOUT_S)
        back = rig.sim.events('level', mark, count=2, timeout=30.0)
        assert rig.levels(mark)[:2] == [('0', 'F', 'command'), ('F', '0', 'command')]
        # "No danger" came back only once the respawned source (1 s later) was publishing.
        assert float(back[1]['t_mono']) > killed_at + 1.0
        assert rig.pid('haptics') == haptics and alive(haptics)     # not restarted
        assert rig.launch.process.poll() is None
        mark = rig.sim.mark()
        os.killpg(rig.launch.process.pid, signal.SIGINT)            # the user's clean stop
        assert rig.launch.process.wait(TIMEOUT_S) == 0, rig.launch.output()[-3000:]
        frames = rig.sim.events('frame', mark)
        assert (frames[-1]['pattern'], frames[-1]['hold_ms']) == ('0', '0'), frames[-3:]
        time.sleep(1.0)                                            # twice hold_ms
        assert rig.levels(mark) == []                              # no F: off for good


def test_without_respawn_the_launcher_stops_with_sigterm_and_the_device_stays_in_fault(
        tmp_path):
    with Rig(tmp_path, respawn=False) as rig:
        mark = rig.sim.mark()
        os.kill(rig.pid('source'), signal.SIGKILL)
        assert rig.launch.process.wait(TIMEOUT_S) == 128 + 9, rig.launch.output()[-3000:]
        assert 'source was killed by signal 9 (SIGKILL): stopping the others' \
            in rig.launch.output()
        stopped = next(x for x in rig.launch.lines if x.startswith('[launch] stopped:'))
        assert 'source=137' in stopped and 'haptics=143' in stopped   # SIGTERM, not Ctrl-C
        time.sleep(1.0)
        assert rig.levels(mark) == [('0', 'F', 'command')], rig.levels(mark)


def test_children_die_with_a_killed_launcher_and_leave_the_device_in_fault(tmp_path):
    with Rig(tmp_path, respawn=True) as rig:
        children = [rig.pid('source'), rig.pid('haptics')]
        mark = rig.sim.mark()
        os.kill(rig.launch.process.pid, signal.SIGKILL)
        try:
            for pid in children:
                wait_until(lambda: not alive(pid), f'child {pid} to die with the launcher')
        finally:   # the launcher is gone: a failure here must not leave its children behind
            for pid in filter(alive, children):
                os.kill(pid, signal.SIGKILL)
        time.sleep(1.0)
        assert rig.levels(mark) == [('0', 'F', 'command')], rig.levels(mark)
