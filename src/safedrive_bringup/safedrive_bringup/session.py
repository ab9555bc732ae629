# SPDX-License-Identifier: Apache-2.0
"""A running safedrive graph for the demo and the benchmark: emulator, nodes, recorder.

    with GraphSession(out_dir) as session:        # starts emulator + five nodes
        session.record(out_dir / 'run1')           # starts a recorder of every topic
        session.play(bag, rate=1.0)                # real player; returns its output
        session.stop_recording()
"""
import os
from pathlib import Path
import re
import signal
import subprocess
import sys
import time

from safedrive_bringup.graph_config import load_graph, ProcessSpec
from safedrive_bringup.launcher import Launcher
from safedrive_common.env import run_environment
from safedrive_common.paths import package_share

# The player decodes the bag's images before the first frame (up to this much in memory:
# a 1242x375 rgb8 frame is 1.4 MB), so the replay costs next to no CPU while the graph runs.
PRELOAD_MB = 1024
# /clock between messages (the player also publishes it at each new bag time): every node
# on sim time wakes for each one; the nodes' own timers run on the steady clock.
CLOCK_HZ = 10.0
# A player that falls behind by more than this (descheduled on a loaded machine) moves the
# rest of its schedule instead of publishing the backlog of frames in a burst, which the
# detector's depth-1 image queue would turn into drops that are the player's, not its own.
MAX_LATENESS_S = 0.02
# Subscribers each topic needs from the graph's own nodes before a bag may start.
# What each node subscribes to under the default topic names. Before the bag plays, every
# one of them must be seen: a node that subscribes late (the last started, under load)
# loses the first frames, and counting one subscriber a topic let the danger node's
# /tracks subscription be stood in for by viz's.
NODE_SUBSCRIPTIONS = {
    'safedrive-detect': ('/camera/image_raw',),
    'safedrive-ranging': ('/camera/camera_info', '/detections'),
    'safedrive-tracker': ('/ranged_objects', '/vehicle/twist', '/camera/camera_info'),
    'safedrive-danger': ('/tracks', '/vehicle/twist'),
    'safedrive-haptics': ('/danger',),
    'safedrive-viz': ('/detections', '/ranged_objects', '/tracks', '/danger'),
    'safedrive-egomotion': ('/camera/image_raw', '/camera/camera_info', '/detections'),
}


# Subscriptions every rclpy node may have besides its own inputs (sim time, parameters).
INFRASTRUCTURE_TOPICS = frozenset({'/clock', '/parameter_events'})


def node_subscriptions(spec):
    """The topics a graph process subscribes to by NODE_SUBSCRIPTIONS, with the topic
    remappings of its command line."""
    remapped = _remappings(spec.argv)
    return {remapped.get(t, t) for t in NODE_SUBSCRIPTIONS.get(Path(spec.argv[0]).name, ())}


def expected_subscriptions(graph):
    """{topic: subscriber count} of the graph's processes."""
    counts = {}
    for spec in graph:
        for topic in node_subscriptions(spec):
            counts[topic] = counts.get(topic, 0) + 1
    return counts


def _remappings(argv):
    """{'/from': '/to'} of a node's `-r from:=to` topic arguments (names made absolute
    as in the root namespace, where the session runs every node)."""
    pairs = [argv[i + 1] for i, arg in enumerate(argv[:-1]) if arg in ('-r', '--remap')]
    remapped = {}
    for pair in pairs:
        source, _, target = pair.partition(':=')
        if target and not source.startswith('__'):
            remapped['/' + source.lstrip('/')] = '/' + target.lstrip('/')
    return remapped


def executable(name):
    return str(Path(sys.executable).parent / name)


class GraphError(RuntimeError):
    """The graph did not start or connect."""


class GraphSession:

    def __init__(self, out_dir, connect_timeout_s=120.0, parameters=None, without=(),
                 graph_file=None, sim_time=True):
        self.out_dir = Path(out_dir)
        self.logs = self.out_dir / 'logs'
        self.pty_link = self.out_dir / 'haptics.pty'
        self.connect_timeout_s = connect_timeout_s
        self.parameters = parameters or {}
        self.recorder = None
        self.recorder_excludes = set()
        self.player_cpu_s = float('nan')          # the player's CPU while it played
        self.player_total_cpu_s = float('nan')    # ... and over its whole process
        self.player_shifts = (0, 0.0)    # times the player fell behind, ms in all
        os.environ.update(run_environment())   # one domain for every process of the run
        # sim_time: the nodes run on the player's /clock, so the danger node's freshness
        # check against its own clock holds for recorded (2011) stamps as it does live.
        self.sim_time = sim_time
        graph_file = graph_file or package_share('safedrive_bringup') / 'config' / 'graph.yaml'
        graph = load_graph(graph_file, {'HAPTICS_PORT': str(self.pty_link)})
        unknown = set(without) - {spec.name for spec in graph}
        if unknown:
            raise GraphError(f'without {sorted(unknown)}: no such process in graph.yaml')
        # `without`: optional processes left out (e.g. the display node in a benchmark).
        graph = [spec for spec in graph if spec.name not in without]
        for spec in graph:
            values = {'use_sim_time': 'true'} if sim_time else {}
            values.update(self.parameters.get(spec.name, {}))
            for key, value in values.items():
                spec.argv += ['-p', f'{key}:={value}']
        sim = ProcessSpec('haptics_sim', [executable('safedrive-haptics-sim'),
                                          '--link', str(self.pty_link)],
                          ready_line='SIM port', required=False)
        self.subscriptions = expected_subscriptions(graph)
        # {process: topics} as NODE_SUBSCRIPTIONS has them, and as the running nodes told
        # DDS (filled by wait_until_connected; a test compares the two, so the table cannot
        # silently fall behind a node that gained an input).
        self.table_subscriptions = {spec.name: node_subscriptions(spec) for spec in graph
                                    if Path(spec.argv[0]).name in NODE_SUBSCRIPTIONS}
        self.seen_subscriptions = {}
        self.node_count = len(graph)       # with sim time each node subscribes to /clock
        self.launcher = Launcher([sim, *graph], log_dir=self.logs)
        self.say = self.launcher.say

    def __enter__(self):
        self.out_dir.mkdir(parents=True, exist_ok=True)
        if not self.launcher.start():
            self.launcher.stop()
            raise GraphError('a process of the graph did not start; see ' + str(self.logs))
        return self

    def __exit__(self, *exc):
        self.stop_recording()
        self.launcher.stop()

    def node_pids(self):
        return {name: p.pid for name, p in self.launcher.children.items()}

    def wait_until_connected(self, extra_subscribers=0, not_extra=()):
        """Poll the ROS graph until every node's subscriptions are seen (+ the recorder's)."""
        import rclpy

        expected = {t: n + (extra_subscribers if t not in not_extra else 0)
                    for t, n in self.subscriptions.items()}
        rclpy.init()
        node = rclpy.create_node('safedrive_session_probe')
        try:
            deadline = time.monotonic() + self.connect_timeout_s
            while True:
                missing = {t: n for t, n in expected.items() if node.count_subscribers(t) < n}
                if not missing:
                    self._read_node_subscriptions(node)
                    return
                if time.monotonic() > deadline:
                    short = ', '.join(f'{t} ({node.count_subscribers(t)}/{n})'
                                      for t, n in missing.items())
                    raise GraphError(f'graph not connected in time; short of subscribers: {short}')
                died = self.launcher.first_exit(timeout_s=0.0)
                if died:
                    raise GraphError(f'{died[0]} exited with code {died[1]} while starting')
                rclpy.spin_once(node, timeout_sec=0.2)
        finally:
            node.destroy_node()
            rclpy.shutdown()

    def _read_node_subscriptions(self, node, wait_s=5.0):
        """seen_subscriptions from the ROS graph: each node's subscribed topics but
        INFRASTRUCTURE_TOPICS, polled until each holds its table's (or wait_s passed)."""
        import rclpy

        deadline = time.monotonic() + wait_s
        while True:
            seen = {}
            for name in self.table_subscriptions:
                try:
                    pairs = node.get_subscriber_names_and_types_by_node(name, '/')
                except Exception:     # not discovered yet (rclpy raises NodeNameNonExistentError)
                    pairs = []
                seen[name] = {topic for topic, _ in pairs} - INFRASTRUCTURE_TOPICS
            self.seen_subscriptions = seen
            if (all(seen[n] >= t for n, t in self.table_subscriptions.items())
                    or time.monotonic() > deadline):
                return
            rclpy.spin_once(node, timeout_sec=0.1)

    def record(self, bag_dir, exclude=(), topics=None):
        """Record every topic but `exclude` (or only `topics`) into `bag_dir`; return once
        the recorder listens."""
        self.stop_recording()
        self.recorder_excludes = set(exclude) | (
            set(self.subscriptions) - set(topics) if topics is not None else set())
        selection = list(topics) if topics is not None else ['--all']
        self.recorder = subprocess.Popen(
            [executable('safedrive-record'), '-o', str(bag_dir), *selection,
             *(['--exclude', *exclude] if exclude else [])],
            env=os.environ.copy(), stdout=open(self.logs / 'recorder.log', 'a'),
            stderr=subprocess.STDOUT, start_new_session=True)
        self.wait_until_connected(extra_subscribers=1, not_extra=self.recorder_excludes)

    def stop_recording(self, timeout_s=30.0):
        if self.recorder is None:
            return None
        self.recorder.send_signal(signal.SIGINT)   # the recorder closes the bag properly
        try:
            code = self.recorder.wait(timeout_s)
        except subprocess.TimeoutExpired:
            self.recorder.kill()
            code = self.recorder.wait()
        self.recorder = None
        return code

    def play(self, bag, rate=1.0, drain_s=3.0, publish_log=None):
        """Replay `bag` (blocking); then give the pipeline `drain_s` to finish."""
        self.say(f'playing {bag} at rate {rate}')
        # Each played topic needs its nodes and, while recording, the recorder matched
        # before the first message, and /clock every node (else a node's clock reads 0 and
        # the danger node rightly calls its tracks invalid); the player also waits for
        # every subscriber it knows of.
        recorded = self.recorder is not None and not self.recorder_excludes
        subscribers = 1 + recorded
        expected = {topic: count + (self.recorder is not None
                                    and topic not in self.recorder_excludes)
                    for topic, count in self.subscriptions.items()}
        if self.sim_time:
            expected['/clock'] = self.node_count
        player = subprocess.Popen(
            [executable('safedrive-play'), str(bag), '--rate', str(rate), '--decompress',
             '--preload', str(PRELOAD_MB), '--max-lateness', str(MAX_LATENESS_S),
             '--wait-for-subscribers', '30', '--min-subscribers', str(subscribers),
             '--expect', *(f'{topic}={count}' for topic, count in sorted(expected.items())),
             *(['--clock', '--clock-hz', str(CLOCK_HZ)] if self.sim_time else []),
             *(['--publish-log', str(publish_log)] if publish_log else [])],
            env=os.environ.copy(), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        output = player.stdout.read()
        # wait4 also gives the player's CPU time (the benchmark reports it).
        _, status, usage = os.wait4(player.pid, 0)
        player.returncode = os.waitstatus_to_exitcode(status)
        self.player_total_cpu_s = usage.ru_utime + usage.ru_stime
        playing = re.search(r'^\[play\] cpu while playing ([0-9.]+) s', output, re.MULTILINE)
        self.player_cpu_s = float(playing.group(1)) if playing else float('nan')
        behind = re.search(r'^\[play\] fell behind (\d+) time\(s\): schedule moved by '
                           r'([0-9.]+) ms', output, re.MULTILINE)
        self.player_shifts = (int(behind.group(1)), float(behind.group(2))) if behind \
            else (0, 0.0)
        with open(self.logs / 'player.log', 'a') as log:
            log.write(output)
        died = self.launcher.first_exit(timeout_s=drain_s)
        if died:
            raise GraphError(f'{died[0]} exited with code {died[1]} during the replay')
        if player.returncode != 0:
            raise GraphError(f'player failed with code {player.returncode}:\n{output}')
        return output
