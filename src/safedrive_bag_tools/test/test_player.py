# SPDX-License-Identifier: Apache-2.0
"""safedrive-play in its own process, received by rclpy subscriptions in this process."""
import re
import threading
import time

import cv2
import numpy as np
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosbags.rosbag2 import Reader
from safedrive_bag_tools import messages
from safedrive_bag_tools.bagio import AtomicBagWriter
from safedrive_bag_tools.kitti2bag import ConversionOptions, convert_drive
from safedrive_bag_tools.player import message_class
from safedrive_common.testing import ManagedProcess, venv_script

RELIABLE_DEEP = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                           reliability=ReliabilityPolicy.RELIABLE,
                           durability=DurabilityPolicy.VOLATILE)


def bag_messages(bag):
    """{topic: [(log time ns, cdr bytes), ...]} as stored, and {topic: type}."""
    topics, types = {}, {}
    with Reader(bag) as reader:
        for connection, stamp, data in reader.messages():
            topics.setdefault(connection.topic, []).append((stamp, bytes(data)))
            types[connection.topic] = connection.msgtype
    return topics, types


class Listener:
    """Raw subscriptions in this process, spun in a background thread."""

    def __init__(self, types, raw=True):
        self.context = rclpy.Context()
        self.context.init()
        self.node = rclpy.create_node('bag_tools_test_listener', context=self.context)
        self.received = {topic: [] for topic in types}
        self.lock = threading.Lock()
        for topic, msgtype in types.items():
            self.node.create_subscription(message_class(msgtype), topic,
                                          self._callback(topic), RELIABLE_DEEP, raw=raw)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.running = True
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _callback(self, topic):
        def store(msg):
            with self.lock:
                self.received[topic].append((time.monotonic(), msg))
        return store

    def _spin(self):
        while self.running:
            self.executor.spin_once(timeout_sec=0.05)

    def wait_for(self, counts, timeout_s=30.0):
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            with self.lock:
                if all(len(self.received[t]) >= n for t, n in counts.items()):
                    return True
            time.sleep(0.05)
        return False

    def close(self):
        self.running = False
        self.thread.join(5)
        self.executor.shutdown()
        self.node.destroy_node()
        self.context.try_shutdown()


@pytest.fixture
def listener_factory():
    listeners = []

    def make(types, raw=True):
        listeners.append(Listener(types, raw))
        return listeners[-1]
    yield make
    for listener in listeners:
        listener.close()


def play(bag, *args):
    return ManagedProcess([venv_script('safedrive-play'), str(bag), *args], name='play')


def lateness_line(process):
    return next((line for line in process.lines if line.startswith('[play] lateness')), '')


@pytest.mark.parametrize('rate, preload_mb', [(1.0, 0), (2.0, 0), (2.0, 1000)])
def test_every_message_arrives_in_order_with_the_bag_timing(bag_0002, listener_factory,
                                                            rate, preload_mb):
    """Byte-identical to the bag, also when the messages were preloaded."""
    expected, types = bag_messages(bag_0002)
    listener = listener_factory(types)
    with play(bag_0002, '--rate', str(rate), '--wait-for-subscribers', '20',
              '--preload', str(preload_mb)) as player:
        assert listener.wait_for({t: len(m) for t, m in expected.items()}), \
            player.output()
        assert player.process.wait(30) == 0, player.output()
    print(f'rate {rate}: {lateness_line(player)}')
    for topic, stored in expected.items():
        got = listener.received[topic]
        assert [data for _, data in got] == [data for _, data in stored], \
            f'{topic}: messages differ, are missing or out of order'
    # Timing: first to last image over the bag's span / rate (loose: a loaded machine).
    images = expected['/camera/image_raw']
    bag_span = (images[-1][0] - images[0][0]) * 1e-9
    arrivals = [t for t, _ in listener.received['/camera/image_raw']]
    span = arrivals[-1] - arrivals[0]
    print(f'rate {rate}: images arrived over {span:.3f} s; bag span {bag_span:.3f} s')
    assert 0.7 * bag_span / rate < span < bag_span / rate + 0.5
    summary = re.search(r'/camera/image_raw: (\d+) ', player.output())
    assert summary and int(summary.group(1)) == len(images)
    preloaded = re.search(r'cpu while playing [0-9.]+ s \((\d+) messages preloaded\)',
                          player.output())
    total = sum(len(m) for m in expected.values())
    assert preloaded and int(preloaded.group(1)) == (total if preload_mb else 0)


def test_publish_log_has_every_message_with_its_publish_time(bag_0002, listener_factory,
                                                             tmp_path):
    expected, types = bag_messages(bag_0002)
    listener = listener_factory(types)
    log = tmp_path / 'published.csv'
    before_ns = time.time_ns()
    with play(bag_0002, '--wait-for-subscribers', '20', '--publish-log', log) as player:
        assert listener.wait_for({t: len(m) for t, m in expected.items()}), player.output()
        assert player.process.wait(30) == 0, player.output()
    rows = [line.split(',') for line in log.read_text().splitlines()]
    for topic, stored in expected.items():
        assert [int(stamp) for t, stamp, _ in rows if t == topic] == [s for s, _ in stored]
    published = [int(ns) for _, _, ns in rows]
    assert before_ns < published[0] and published == sorted(published)


@pytest.fixture(scope='module')
def png_bag(drive_0002, tmp_path_factory):
    bag = tmp_path_factory.mktemp('png') / 'drive_0002_png'
    convert_drive(drive_0002, bag, ConversionOptions(compress='png', progress=False))
    return bag


@pytest.mark.parametrize('preload_mb', [0, 2])   # 2 MB: 2 images of 1.4 MB preloaded, 8 live
def test_decompress_gives_the_rgb8_image_of_a_camera_driver(png_bag, drive_0002,
                                                            listener_factory, preload_mb):
    listener = listener_factory({'/camera/image_raw': 'sensor_msgs/msg/Image'}, raw=False)
    with play(png_bag, '--decompress', '--topics', '/camera/image_raw/compressed',
              '--preload', str(preload_mb)) as player:
        assert listener.wait_for({'/camera/image_raw': 10}), player.output()
        assert player.process.wait(30) == 0, player.output()
    assert f'({2 if preload_mb else 0} messages preloaded)' in player.output()
    assert len(listener.received['/camera/image_raw']) == 10
    for frame, (_, image) in enumerate(listener.received['/camera/image_raw']):
        png = cv2.imread(str(drive_0002 / 'image_02' / 'data' / f'{frame:010d}.png'))
        assert (image.encoding, image.width, image.height) == ('rgb8', 1242, 375)
        pixels = np.frombuffer(bytes(image.data), np.uint8).reshape(375, 1242, 3)
        assert np.array_equal(pixels, png[..., ::-1]), f'frame {frame}'
        assert image.header.frame_id == 'camera_optical_frame'


def test_a_bad_compressed_image_is_skipped_with_a_warning(tmp_path, listener_factory):
    bag = tmp_path / 'one_bad'
    good = messages.encode_image(np.full((20, 30, 3), 200, np.uint8), 'jpeg')
    with AtomicBagWriter(bag) as writer:
        for index, data in enumerate((good, b'not a jpeg', good)):
            stamp = 10**18 + index * 100_000_000
            writer.write('/cam/compressed', messages.COMPRESSED_IMAGE, stamp,
                         messages.serialize(messages.compressed_image(data, 'jpeg', stamp, 'c')))
    listener = listener_factory({'/cam': 'sensor_msgs/msg/Image'}, raw=False)
    with play(bag, '--decompress') as player:
        assert player.process.wait(30) == 0, player.output()
    assert listener.wait_for({'/cam': 2}, timeout_s=5)
    stamps = [m.header.stamp.nanosec for _, m in listener.received['/cam']]
    assert stamps == [0, 200_000_000]
    assert 'skipped: cannot decode CompressedImage' in player.output()


def test_start_and_topics_select_what_is_played(bag_0002, listener_factory):
    expected, types = bag_messages(bag_0002)
    start = expected['/camera/image_raw'][0][0]
    later = [data for stamp, data in expected['/vehicle/twist'] if stamp >= start + 0.5e9]
    assert 0 < len(later) < len(expected['/vehicle/twist'])
    listener = listener_factory(types)
    with play(bag_0002, '--start', '0.5', '--topics', '/vehicle/twist') as player:
        assert listener.wait_for({'/vehicle/twist': len(later)}), player.output()
        assert player.process.wait(30) == 0
    time.sleep(0.3)
    assert [data for _, data in listener.received['/vehicle/twist']] == later
    assert not listener.received['/camera/image_raw']


def test_clock_follows_bag_time(bag_0002, listener_factory):
    expected, _ = bag_messages(bag_0002)
    stamps = [stamp for messages in expected.values() for stamp, _ in messages]
    listener = listener_factory({'/clock': 'rosgraph_msgs/msg/Clock'}, raw=False)
    with play(bag_0002, '--clock', '--topics', '/vehicle/twist',
              '--wait-topics', '/clock') as player:
        assert player.process.wait(30) == 0, player.output()
    time.sleep(0.3)
    clock = [m.clock.sec * 1_000_000_000 + m.clock.nanosec
             for _, m in listener.received['/clock']]
    assert len(clock) > 20   # 40 Hz over about one second
    assert all(a < b for a, b in zip(clock, clock[1:])), 'bag time repeated or backwards'

    assert min(stamps) <= clock[0] and clock[-1] <= max(stamps)


@pytest.mark.parametrize('preload_mb', ['0', '0.0003', '1000'])  # none, a few, all
def test_loop_starts_again_until_stopped(bag_0002, listener_factory, preload_mb):
    expected, types = bag_messages(bag_0002)
    twists = [data for _, data in expected['/vehicle/twist']]
    listener = listener_factory({'/vehicle/twist': types['/vehicle/twist']})
    with play(bag_0002, '--loop', '--rate', '4', '--topics', '/vehicle/twist',
              '--preload', preload_mb) as player:
        assert listener.wait_for({'/vehicle/twist': 2 * len(twists) + 1}), player.output()
    assert player.process.returncode == 0
    got = [data for _, data in listener.received['/vehicle/twist']]
    assert got[:2 * len(twists)] == twists * 2
    assert '[play] published' in player.output()


def test_unknown_topic_is_an_error_naming_the_bag_topics(bag_0002):
    with play(bag_0002, '--topics', '/nope') as player:
        assert player.process.wait(30) == 2
    assert 'no topic /nope' in player.output() and '/vehicle/twist' in player.output()


def test_start_past_the_end_is_an_error(bag_0002):
    with play(bag_0002, '--start', '30') as player:
        assert player.process.wait(30) == 2
    assert '--start 30 s is outside the bag, which lasts' in player.output()


def test_excluded_topics_are_not_played_and_tf_static_is_latched(bag_0002, listener_factory):
    """/tf_static replays transient local (as recorded): a subscriber that joins after it
    was published still gets it, also when --start skipped the moment it was written."""
    expected, types = bag_messages(bag_0002)
    listener = listener_factory({'/vehicle/twist': types['/vehicle/twist']})
    with play(bag_0002, '--exclude', '/vehicle/twist', '/camera/image_raw', '--start', '0.3',
              '--rate', '0.25',
              '--wait-for-subscribers', '0') as player:
        time.sleep(0.5)
        late = rclpy.Context()
        late.init()
        node = rclpy.create_node('late_tf_listener', context=late)
        got = []
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        node.create_subscription(message_class('tf2_msgs/msg/TFMessage'), '/tf_static',
                                 got.append, latched, raw=True)
        executor = SingleThreadedExecutor(context=late)
        executor.add_node(node)
        deadline = time.monotonic() + 10
        while not got and time.monotonic() < deadline and player.process.poll() is None:
            executor.spin_once(timeout_sec=0.05)
        executor.shutdown()
        node.destroy_node()
        late.try_shutdown()
        assert player.process.wait(30) == 0, player.output()
    assert got == [expected['/tf_static'][0][1]], player.output()
    assert not listener.received['/vehicle/twist']
    assert '/vehicle/twist' not in player.output() and '/camera/camera_info' in player.output()


@pytest.mark.parametrize('rate', ['0', '-1', 'nan'])
def test_a_rate_not_above_zero_is_refused_before_any_node(bag_0002, rate):
    with play(bag_0002, '--rate', rate) as player:
        assert player.process.wait(30) == 2
    assert f'argument --rate: {rate} must be > 0' in player.output()


@pytest.mark.parametrize('max_lateness', [None, '0.03'])
def test_a_stalled_player_shifts_its_schedule_instead_of_a_burst(bag_0002, listener_factory,
                                                                 max_lateness):
    """The player is stopped (SIGSTOP) for 0.5 s mid-bag: with --max-lateness the images
    keep their recorded 0.1 s spacing after it; without, the backlog comes in a burst."""
    import signal
    expected, types = bag_messages(bag_0002)
    count = len(expected['/camera/image_raw'])
    listener = listener_factory({'/camera/image_raw': types['/camera/image_raw']})
    extra = ['--max-lateness', max_lateness] if max_lateness else []
    with play(bag_0002, '--topics', '/camera/image_raw', '--preload', '100',
              '--wait-for-subscribers', '20', *extra) as player:
        assert listener.wait_for({'/camera/image_raw': 2}), player.output()
        player.process.send_signal(signal.SIGSTOP)
        time.sleep(0.5)
        player.process.send_signal(signal.SIGCONT)
        assert listener.wait_for({'/camera/image_raw': count}), player.output()
        assert player.process.wait(30) == 0, player.output()
    arrivals = [t for t, _ in listener.received['/camera/image_raw']]
    gaps = [b - a for a, b in zip(arrivals, arrivals[1:])]
    print(max_lateness, [round(g, 3) for g in gaps])
    assert [d for _, d in listener.received['/camera/image_raw']] == \
        [d for _, d in expected['/camera/image_raw']]
    if max_lateness:
        assert min(gaps) > 0.05, gaps
        assert re.search(r'fell behind \d+ time\(s\)', player.output()), player.output()
    else:
        assert min(gaps) < 0.03, gaps   # the backlog in a burst
        assert 'fell behind' not in player.output()


def test_expect_waits_for_the_subscribers_a_graph_runs(bag_0002, listener_factory):
    """--expect TOPIC=N: the player's own discovery may not know every subscriber yet; the
    graph that starts it does. One listener of the two expected: it waits, then says so."""
    listener_factory({'/vehicle/twist': 'geometry_msgs/msg/TwistStamped'})
    with play(bag_0002, '--topics', '/vehicle/twist', '--wait-for-subscribers', '2',
              '--expect', '/vehicle/twist=2') as player:
        assert player.process.wait(60) == 0
    assert '[play] started without subscribers on: /vehicle/twist' in player.output()


def test_a_malformed_expect_is_a_usage_error(bag_0002):
    with play(bag_0002, '--expect', 'camera=2') as player:
        assert player.process.wait(30) == 2
    assert "--expect 'camera=2': expected /topic=N" in player.output()
