# SPDX-License-Identifier: Apache-2.0
"""safedrive-play: publish a rosbag2 bag with its original timing (scaled by --rate).

The serialized CDR goes straight to rclpy publishers (Publisher.publish accepts bytes):
no per-message deserialization, except CompressedImage with --decompress, which becomes
the rgb8 sensor_msgs/Image a live camera driver would publish on /camera/image_raw.
--preload MB reads (and decompresses) messages before the first one is published, until
MB megabytes are held, so a replay costs almost no CPU beside the graph it feeds (a JPEG frame of
KITTI costs about 8 ms to decode and re-serialize); the rest is read while playing.
/clock is published only when bag time advances (never twice with the same value).
--max-lateness S: a message later than S (the player was descheduled, a slow disk) moves
the rest of the schedule by its lateness instead of playing the backlog in a burst, so
messages never come closer together than recorded (a depth-1 image subscriber would
otherwise lose the burst's frames to the player, not to its own speed).
Any type with an installed ROS interface package plays; each topic is offered with the
QoS its publishers offered when it was recorded (the bag's offered_qos_profiles), so
/tf_static replays latched.

Python API (the demo and benchmark use it):
    summary = play_bag('bags/kitti_2011_09_26_drive_0052', PlayOptions(decompress=True))
or, inside a running rclpy context with a node of your own:
    summary = BagPlayer(node, bag, options).play(stop_event)
"""
import argparse
from dataclasses import dataclass, field
import importlib
import itertools
import signal
import sys
import threading
import time

import numpy as np
from rosbags.rosbag2 import Reader

from safedrive_bag_tools.bagio import from_bag_qos
from safedrive_bag_tools.messages import COMPRESSED_IMAGE, decode_compressed_to_image, IMAGE

SETTLE_S = 0.3   # after matching: the subscriber side may still be matching the writer
ACK_TIMEOUT_S = 2.0  # at the end: bounded wait for reliable subscribers to acknowledge


@dataclass
class PlayOptions:
    rate: float = 1.0
    loop: bool = False
    start_s: float = 0.0              # skip the first start_s seconds of the bag
    topics: list = None               # bag topics to play; None: all
    exclude: list = None              # bag (or output) topics never to play
    clock: bool = False               # publish /clock (rosgraph_msgs/Clock) with bag time
    clock_hz: float = 40.0
    decompress: bool = False          # CompressedImage X/compressed -> rgb8 Image on X
    wait_for_subscribers_s: float = 5.0   # bounded wait before the first message; 0: none
    wait_topics: list = None          # output topics that must be matched; None: all
    min_subscribers: int = 1          # subscribers each wait topic needs before playing
    expected_subscribers: dict = None  # {topic: n}: per-topic minimum (what a graph knows
    #                                   it runs; the player's own discovery may lag)
    publish_log: str = None           # CSV file: topic, bag stamp ns, publish time ns (UTC)
    preload_mb: float = 0.0           # read and decode before playing until this is held
    max_lateness_s: float = None      # later than this: shift the schedule; None: catch up


@dataclass
class PlaybackSummary:
    counts: dict = field(default_factory=dict)     # output topic -> messages published
    lateness_s: list = field(default_factory=list)  # publish time - scheduled time, all
    topic_lateness_s: dict = field(default_factory=dict)  # the same per output topic
    wall_s: float = 0.0
    bag_s: float = 0.0
    unmatched_topics: list = field(default_factory=list)
    loops: int = 0
    preloaded: int = 0      # messages held in memory before playing (per pass)
    cpu_s: float = 0.0      # CPU time of this process while playing (all its threads)
    shifts: list = field(default_factory=list)   # schedule moved by these [s] (max_lateness)

    def lateness_percentile_ms(self, q, topic=None):
        values = self.lateness_s if topic is None else self.topic_lateness_s.get(topic, [])
        return float(np.percentile(values, q) * 1e3) if values else 0.0

    def _lateness_text(self, topic=None):
        return ', '.join(f'{name} {self.lateness_percentile_ms(q, topic):.2f}'
                         for name, q in (('median', 50), ('p99', 99), ('max', 100)))

    def format(self):
        lines = [f'[play] published {sum(self.counts.values())} messages in {self.wall_s:.2f} s '
                 f'(bag time {self.bag_s:.2f} s, {self.loops} pass(es))']
        lines += [f'[play]   {topic}: {count} (lateness ms {self._lateness_text(topic)})'
                  for topic, count in self.counts.items()]
        lines.append(f'[play] lateness {self._lateness_text()} ms')
        lines.append(f'[play] cpu while playing {self.cpu_s:.3f} s '
                     f'({self.preloaded} messages preloaded)')
        if self.shifts:
            lines.append(f'[play] fell behind {len(self.shifts)} time(s): schedule moved by '
                         f'{sum(self.shifts) * 1e3:.1f} ms in all (max '
                         f'{max(self.shifts) * 1e3:.1f} ms), no burst')
        if self.unmatched_topics:
            lines.append('[play] started without subscribers on: '
                         + ', '.join(self.unmatched_topics))
        return '\n'.join(lines)


def message_class(msgtype):
    """'sensor_msgs/msg/Image' -> the rclpy message class (ImportError when not installed)."""
    package, kind, name = msgtype.split('/')
    try:
        return getattr(importlib.import_module(f'{package}.{kind}'), name)
    except (ImportError, AttributeError) as error:
        raise ImportError(f'no Python interface for {msgtype} (install the ROS package '
                          f'{package}): {error}') from None


def _is_latched(qos):
    from rclpy.qos import DurabilityPolicy
    return qos.durability == DurabilityPolicy.TRANSIENT_LOCAL


@dataclass
class _Output:
    topic: str
    msgtype: str
    publisher: object
    decompress: bool
    latched: bool = False     # transient local: late subscribers get the last message


class BagPlayer:
    """Publishes one bag through `node`; call play() (blocking) from any thread."""

    def __init__(self, node, bag_path, options=None):
        self.node, self.options = node, options or PlayOptions()
        self._publish_log = None
        self._preloaded, self._preloaded_raw, self._rest = [], 0, None
        self._last_clock_ns = 0
        if self.options.rate <= 0:
            raise ValueError(f'rate must be > 0, not {self.options.rate}')
        self.reader = Reader(bag_path)
        self.reader.open()
        try:
            self._open_outputs(bag_path)
        except Exception:
            self.reader.close()
            raise
        self.clock_publisher = None
        if self.options.clock:
            from rclpy.qos import QoSProfile
            from rosgraph_msgs.msg import Clock
            self.clock_publisher = node.create_publisher(Clock, '/clock', QoSProfile(depth=1))

    def _open_outputs(self, bag_path):
        options, node = self.options, self.node
        available = sorted({c.topic for c in self.reader.connections})
        wanted = options.topics
        missing = sorted(set(wanted or ()) - set(available))
        if missing:
            raise ValueError(f'{bag_path}: no topic {", ".join(missing)}; the bag has '
                             f'{", ".join(available)}')
        duration_s = (self.reader.end_time - self.reader.start_time) * 1e-9 \
            if self.reader.message_count else 0.0
        if options.start_s < 0 or options.start_s > duration_s:
            raise ValueError(f'{bag_path}: --start {options.start_s:g} s is outside the '
                             f'bag, which lasts {duration_s:.3f} s')
        excluded = set(options.exclude or ())
        self.connections, self.outputs, by_topic = [], {}, {}   # outputs: connection id
        for connection in self.reader.connections:
            topic, msgtype = connection.topic, connection.msgtype
            decompress = options.decompress and msgtype == COMPRESSED_IMAGE
            if decompress:
                topic, msgtype = topic.removesuffix('/compressed'), IMAGE
            if (wanted is not None and connection.topic not in wanted) or \
                    excluded & {connection.topic, topic}:
                continue
            if topic not in by_topic:
                try:
                    msg_class = message_class(msgtype)
                except ImportError as error:
                    if wanted is not None:
                        raise ValueError(f'{bag_path}: {connection.topic}: {error}') from None
                    node.get_logger().warning(f'{connection.topic} not played: {error}')
                    continue
                qos = from_bag_qos(getattr(connection.ext, 'offered_qos_profiles', None),
                                   msgtype, topic)
                by_topic[topic] = _Output(topic, msgtype, node.create_publisher(
                    msg_class, topic, qos), decompress, _is_latched(qos))
            self.connections.append(connection)
            self.outputs[connection.id] = by_topic[topic]
        if not self.connections:
            raise ValueError(f'{bag_path}: nothing to play (topics {", ".join(available)}; '
                             f'excluded {", ".join(sorted(excluded)) or "none"})')

    def close(self):
        self.reader.close()

    def wait_for_subscribers(self, stop_event=None):
        """Wait (bounded) until every wait topic has a subscriber; return the unmatched."""
        wanted = self.options.wait_topics
        publishers = {o.topic: o.publisher for o in self.outputs.values()}
        if self.clock_publisher is not None:
            publishers['/clock'] = self.clock_publisher
        publishers = {t: p for t, p in publishers.items() if wanted is None or t in wanted}
        deadline = time.monotonic() + self.options.wait_for_subscribers_s

        latched = {o.topic for o in self.outputs.values() if o.latched}

        def matched(topic, publisher):
            # Every subscriber discovery knows of must have matched this writer too: a
            # reader still matching would miss the first messages. A latched topic
            # (/tf_static) reaches later subscribers anyway: no minimum for it.
            known = self.node.count_subscribers(topic)
            expected = (self.options.expected_subscribers or {}).get(
                topic, self.options.min_subscribers)
            needed = known if topic in latched else max(expected, known)
            return publisher.get_subscription_count() >= needed

        while True:
            unmatched = sorted(t for t, p in publishers.items() if not matched(t, p))
            if not unmatched or time.monotonic() >= deadline or (
                    stop_event is not None and stop_event.is_set()):
                break
            time.sleep(0.05)
        if len(unmatched) < len(publishers):
            time.sleep(SETTLE_S)
        return unmatched

    def _raw_messages(self):
        """(connection, bag stamp ns, stored bytes) from start_s on, in bag time order."""
        first = self.reader.start_time + int(self.options.start_s * 1e9)
        return itertools.chain(self._latched_before(first),
                               self.reader.messages(connections=self.connections, start=first))

    def _decoded(self, raw):
        """(output, bag stamp ns, payload bytes) of each (connection, stamp, data)."""
        for connection, stamp, data in raw:
            output = self.outputs[connection.id]
            if output.decompress:
                try:
                    data = decode_compressed_to_image(data)
                except ValueError as error:   # one bad image does not stop the replay
                    self.node.get_logger().warning(
                        f'{connection.topic} at {stamp} ns skipped: {error}')
                    continue
            yield output, stamp, bytes(data)

    def preload(self):
        """Read and decode messages until preload_mb is held (done once, before playing)."""
        self._preloaded, self._preloaded_raw = [], 0
        budget = self.options.preload_mb * 1e6
        if budget <= 0:
            return
        held, raw = 0, self._raw_messages()
        for item in raw:
            self._preloaded_raw += 1
            decoded = list(self._decoded([item]))   # empty for a skipped (bad) message
            self._preloaded += decoded
            held += sum(len(data) for _, _, data in decoded)
            if held >= budget:
                break
        self._rest = raw   # the same iterator goes on after the preloaded part

    def _messages(self):
        """One pass: the preloaded messages, then the rest read (and decoded) as played."""
        rest = self._rest
        if rest is None:   # a later pass (--loop) or no preload: read the rest again
            rest = itertools.islice(self._raw_messages(), self._preloaded_raw, None)
        self._rest = None
        return itertools.chain(self._preloaded, self._decoded(rest))

    def _latched_before(self, first):
        """With --start: the last message before it of each latched topic (/tf_static),
        played first at the start time, as a latching publisher would still hold it."""
        latched = [c for c in self.connections if self.outputs[c.id].latched]
        if first <= self.reader.start_time or not latched:
            return []
        last = {}
        for connection, _, data in self.reader.messages(connections=latched, stop=first):
            last[connection.id] = (connection, first, data)
        return list(last.values())

    def _publish_clock(self, bag_ns):
        """Publish bag time; never backwards within a pass (a late wake-up overshoots)."""
        from rosgraph_msgs.msg import Clock
        if int(bag_ns) <= self._last_clock_ns:
            return   # every node wakes for each /clock: no repeats of the same time
        self._last_clock_ns = int(bag_ns)
        msg = Clock()
        msg.clock.sec, msg.clock.nanosec = divmod(self._last_clock_ns, 1_000_000_000)
        self.clock_publisher.publish(msg)

    def _bag_ns_at(self, wall):
        """Bag time (ns) that wall time `wall` (perf_counter) corresponds to."""
        return self._bag_start + int((wall - self._wall_start) * self.options.rate * 1e9)

    def _sleep_until(self, wall_target, stamp, stop_event):
        """Sleep until wall_target (perf_counter), the time of the message at `stamp`.

        Keeps /clock going while it waits, never past `stamp`.
        """
        slice_s = 1.0 / self.options.clock_hz if self.clock_publisher else 0.05
        while True:
            remaining = wall_target - time.perf_counter()
            if remaining <= 0 or (stop_event is not None and stop_event.is_set()):
                return
            time.sleep(min(remaining, slice_s))
            if self.clock_publisher is not None:
                self._publish_clock(min(stamp, self._bag_ns_at(time.perf_counter())))

    def _play_once(self, summary, stop_event):
        """One pass over the bag; False when there was nothing to play or it was stopped."""
        self._wall_start = self._bag_start = stamp = None
        self._last_clock_ns = 0
        for output, stamp, data in self._messages():
            if self._wall_start is None:
                self._wall_start, self._bag_start = time.perf_counter(), stamp
            scheduled = self._wall_start + (stamp - self._bag_start) * 1e-9 / self.options.rate
            self._sleep_until(scheduled, stamp, stop_event)
            if stop_event is not None and stop_event.is_set():
                return False
            if self.clock_publisher is not None:
                self._publish_clock(stamp)
            late = time.perf_counter() - scheduled
            limit = self.options.max_lateness_s
            if limit is not None and late > limit:
                self._wall_start += late      # the rest keeps its recorded spacing
                summary.shifts.append(late)
            summary.lateness_s.append(late)
            summary.topic_lateness_s.setdefault(output.topic, []).append(late)
            output.publisher.publish(data)
            if self._publish_log is not None:
                # System clock, like a recorder's receive times: latencies on one clock.
                self._publish_log.write(f'{output.topic},{stamp},{time.time_ns()}\n')
            summary.counts[output.topic] += 1
        if self._bag_start is None:
            return False
        summary.bag_s += (stamp - self._bag_start) * 1e-9
        summary.loops += 1
        return True

    def play(self, stop_event=None):
        """Publish the bag (again and again with loop); returns a PlaybackSummary."""
        summary = PlaybackSummary(counts={o.topic: 0 for o in self.outputs.values()})
        self.preload()
        summary.preloaded = len(self._preloaded)
        if self.options.wait_for_subscribers_s > 0:
            summary.unmatched_topics = self.wait_for_subscribers(stop_event)
        started, cpu_started = time.perf_counter(), time.process_time()
        self._publish_log = open(self.options.publish_log, 'w') \
            if self.options.publish_log else None
        try:
            while self._play_once(summary, stop_event) and self.options.loop:
                pass
        finally:
            if self._publish_log is not None:
                self._publish_log.close()
        summary.wall_s = time.perf_counter() - started
        summary.cpu_s = time.process_time() - cpu_started
        self.wait_for_delivery()
        return summary

    def wait_for_delivery(self, timeout_s=ACK_TIMEOUT_S):
        """Let reliable subscribers acknowledge the last messages before the node goes."""
        from rclpy.duration import Duration
        deadline = time.monotonic() + timeout_s
        for output in {id(o): o for o in self.outputs.values()}.values():
            remaining = max(0.0, deadline - time.monotonic())
            output.publisher.wait_for_all_acked(Duration(nanoseconds=int(remaining * 1e9)))


def play_bag(bag_path, options=None, stop_event=None, node_name='safedrive_player',
             handle_signals=True):
    """Play a bag in a node of its own (initialises rclpy if needed); returns the summary.

    handle_signals=False leaves SIGINT to the caller (who sets stop_event).
    """
    from safedrive_common.env import configure_process_environment
    configure_process_environment()
    import rclpy
    from rclpy.signals import SignalHandlerOptions
    owns_context = not rclpy.ok()
    if owns_context:
        rclpy.init(signal_handler_options=SignalHandlerOptions.ALL if handle_signals
                   else SignalHandlerOptions.NO)
    node = rclpy.create_node(node_name)
    player = None
    try:
        player = BagPlayer(node, bag_path, options)
        return player.play(stop_event)
    finally:
        if player is not None:
            player.close()
        node.destroy_node()
        if owns_context:
            rclpy.try_shutdown()


def _positive(text):
    """argparse type: a number > 0 (so --rate 0 stops before any node is made)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'{text!r} is not a number') from None
    if not value > 0:
        raise argparse.ArgumentTypeError(f'{text} must be > 0')
    return value


def build_parser():
    parser = argparse.ArgumentParser(
        prog='safedrive-play', description='Publish a rosbag2 bag (MCAP or sqlite3) with its '
        'original timing; serialized messages go to the publishers unchanged.')
    parser.add_argument('bag', help='bag folder (with metadata.yaml)')
    parser.add_argument('--rate', type=_positive, default=1.0,
                        help='time scale, > 0 (default 1)')
    parser.add_argument('--loop', action='store_true', help='start again at the end')
    parser.add_argument('--start', type=float, default=0.0, metavar='S',
                        help='skip the first S seconds of the bag (an error beyond its end)')
    parser.add_argument('--topics', nargs='+', metavar='TOPIC', help='play only these')
    parser.add_argument('--exclude', nargs='+', default=[], metavar='TOPIC',
                        help='never play these (e.g. /vehicle/twist when the graph '
                        'estimates its own ego motion)')
    parser.add_argument('--clock', action='store_true', help='publish /clock with bag time')
    parser.add_argument('--clock-hz', type=float, default=40.0, help='(default 40)')
    parser.add_argument('--decompress', action='store_true',
                        help='publish CompressedImage X/compressed as rgb8 Image on X')
    parser.add_argument('--wait-for-subscribers', type=float, default=5.0, metavar='S',
                        help='wait up to S s for subscribers before the first message '
                        '(default 5; 0: do not wait)')
    parser.add_argument('--publish-log', metavar='CSV',
                        help='write topic,bag stamp ns,publish time ns per message')
    parser.add_argument('--min-subscribers', type=int, default=1, metavar='N',
                        help='subscribers each waited-for topic needs (default 1)')
    parser.add_argument('--expect', nargs='+', default=[], metavar='TOPIC=N',
                        help='a topic needs N subscribers before playing (overrides '
                        '--min-subscribers for it; /clock counts too)')
    parser.add_argument('--wait-topics', nargs='+', metavar='TOPIC',
                        help='output topics to wait for (default: all played topics)')
    parser.add_argument('--max-lateness', type=float, default=None, metavar='S',
                        help='a message later than S seconds moves the rest of the schedule '
                        'instead of the backlog being played in a burst (default: catch up)')
    parser.add_argument('--preload', type=float, default=0.0, metavar='MB',
                        help='read and decode messages before playing until MB megabytes '
                        'are held (a replay then costs little CPU; the rest is read while '
                        'playing; default 0: none)')
    return parser


def _expected_subscribers(pairs):
    """{topic: n} of --expect TOPIC=N arguments; a wrong one is a usage error."""
    expected = {}
    for pair in pairs:
        topic, _, count = pair.rpartition('=')
        if not topic.startswith('/') or not count.isdigit():
            raise ValueError(f'--expect {pair!r}: expected /topic=N (N subscribers)')
        expected[topic] = int(count)
    return expected


def main(argv=None):
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        expected = _expected_subscribers(args.expect)
    except ValueError as error:
        parser.error(str(error))
    options = PlayOptions(
        rate=args.rate, loop=args.loop, start_s=args.start, topics=args.topics,
        exclude=args.exclude, clock=args.clock, clock_hz=args.clock_hz, decompress=args.decompress,
        wait_for_subscribers_s=args.wait_for_subscribers, wait_topics=args.wait_topics,
        min_subscribers=args.min_subscribers, publish_log=args.publish_log,
        expected_subscribers=expected,
        preload_mb=args.preload, max_lateness_s=args.max_lateness)
    stop = threading.Event()
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda *_: stop.set())
    print(f'[play] {args.bag}: rate {args.rate}', flush=True)
    try:
        summary = play_bag(args.bag, options, stop, handle_signals=False)
    except (ValueError, FileNotFoundError) as error:
        print(f'[play] error: {error}', file=sys.stderr)
        return 2
    except Exception as error:  # rosbags ReaderError and friends: one clear line
        print(f'[play] error: {args.bag}: {error}', file=sys.stderr)
        return 2
    print(summary.format(), flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
