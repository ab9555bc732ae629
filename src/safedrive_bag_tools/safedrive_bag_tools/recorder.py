# SPDX-License-Identifier: Apache-2.0
"""safedrive-record: subscribe raw (serialized) and write a rosbag2 MCAP bag.

Topics are found by discovery every --discovery-period seconds, so a topic may appear after
the recorder started; --all records every topic (except /rosout and /parameter_events).
Subscriptions take the QoS of the publishers found (best effort if any publisher is best
effort, else reliable; transient local if all are, so latched /tf_static and /eba/request
are recorded however early they were published) with a deep queue, so nothing is dropped
in the recorder. The bag's offered_qos_profiles are the publishers' own QoS, read when the
first message arrives (a topic may have had no publisher yet when it was subscribed).
Any type whose interface package is installed is recorded (ros_types.ensure_type). On
SIGINT/SIGTERM the bag is closed properly: MCAP summary and metadata.yaml are written and
the folder is moved into place.
"""
import argparse
import signal
import sys
import threading

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from safedrive_bag_tools.bagio import AtomicBagWriter, BagExistsError
from safedrive_bag_tools.player import message_class
from safedrive_bag_tools.ros_types import ensure_type

IGNORED_WITH_ALL = ('/rosout', '/parameter_events')
RECORD_DEPTH = 100


def subscription_qos(publisher_profiles):
    """A QoS that matches all publishers found: best effort if any of them is; transient
    local (to get what latched publishers hold) only if all of them are and reliable."""
    best_effort = any(p.reliability == ReliabilityPolicy.BEST_EFFORT
                      for p in publisher_profiles)
    latched = not best_effort and bool(publisher_profiles) and all(
        p.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in publisher_profiles)
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=RECORD_DEPTH,
        reliability=ReliabilityPolicy.BEST_EFFORT if best_effort
        else ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched
        else DurabilityPolicy.VOLATILE)


class Recorder:
    """Records into `bag` (an open AtomicBagWriter) through `node`."""

    def __init__(self, node, bag, topics=(), all_topics=False, discovery_period_s=1.0,
                 log=print, exclude=()):
        self.node, self.bag, self.log = node, bag, log
        self.wanted = set(topics)
        self.excluded = set(exclude)
        self.all_topics = all_topics
        self.subscriptions = {}
        self._warned = set()
        self._lock = threading.Lock()
        self.discover()
        self.timer = node.create_timer(discovery_period_s, self.discover)

    def discover(self):
        for topic, types in self.node.get_topic_names_and_types():
            if topic in self.subscriptions or not self._wanted(topic):
                continue
            msgtype = types[0]
            try:
                ensure_type(msgtype)
                msg_class = message_class(msgtype)
            except (ImportError, LookupError, ValueError) as error:
                self._warn_once(topic, f'{topic}: not recorded: {error}')
                continue
            publishers = self.node.get_publishers_info_by_topic(topic)
            # A topic with only subscribers so far (the camera input of a graph waiting
            # for a player) is recorded best effort, which matches any publisher that
            # comes later: so the first messages are not missed.
            profiles = [info.qos_profile for info in publishers] or [
                info.qos_profile for info in self.node.get_subscriptions_info_by_topic(topic)]
            if not profiles:
                continue
            if not publishers:
                profiles = [QoSProfile(depth=RECORD_DEPTH,
                                       reliability=ReliabilityPolicy.BEST_EFFORT)]
            self.subscriptions[topic] = self.node.create_subscription(
                msg_class, topic, self._callback(topic, msgtype),
                subscription_qos(profiles), raw=True)
            self.log(f'[record] subscribed {topic} ({msgtype})')

    def _wanted(self, topic):
        if topic in self.excluded:
            return False
        if topic in self.wanted:
            return True
        return self.all_topics and topic not in IGNORED_WITH_ALL

    def _warn_once(self, key, text):
        if key not in self._warned:
            self._warned.add(key)
            self.log(f'[record] warning: {text}')

    def _callback(self, topic, msgtype):
        added = []

        def write(data):
            stamp = self.node.get_clock().now().nanoseconds
            with self._lock:
                if not added:
                    # A message came, so a publisher exists: store what it offers.
                    offered = [info.qos_profile
                               for info in self.node.get_publishers_info_by_topic(topic)]
                    self.bag.add_topic(topic, msgtype, offered or None)
                    added.append(True)
                self.bag.write(topic, msgtype, stamp, data)
        return write

    def missing_topics(self):
        return sorted(self.wanted - set(self.subscriptions))

    def close(self):
        self.timer.cancel()
        for subscription in self.subscriptions.values():
            self.node.destroy_subscription(subscription)
        self.subscriptions.clear()


def build_parser():
    parser = argparse.ArgumentParser(
        prog='safedrive-record', description='Record topics (serialized, unchanged) into a '
        'rosbag2 MCAP bag; SIGINT/SIGTERM close it cleanly.')
    parser.add_argument('topics', nargs='*', metavar='TOPIC', help='topics to record')
    parser.add_argument('-o', '--output', required=True, help='bag folder to create')
    parser.add_argument('--all', action='store_true', help='record every topic discovered')
    parser.add_argument('--exclude', nargs='+', default=[], metavar='TOPIC',
                        help='never record these (e.g. raw images in a benchmark)')
    parser.add_argument('--discovery-period', type=float, default=1.0, metavar='S',
                        help='look for new topics every S seconds (default 1)')
    parser.add_argument('--overwrite', action='store_true', help='replace the output bag')
    return parser


def main(argv=None):
    args = build_parser().parse_args(argv)
    if not args.topics and not args.all:
        print('[record] error: name TOPICs or pass --all', file=sys.stderr)
        return 2
    from safedrive_common.env import configure_process_environment
    configure_process_environment()
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions

    stop = threading.Event()
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda *_: stop.set())
    try:
        bag = AtomicBagWriter(args.output, overwrite=args.overwrite).open()
    except (BagExistsError, OSError) as error:
        print(f'[record] error: {error}', file=sys.stderr)
        return 2
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node('safedrive_recorder')
    recorder = Recorder(node, bag, args.topics, args.all, args.discovery_period,
                        log=lambda text: print(text, flush=True), exclude=args.exclude)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    print(f'[record] recording to {args.output}', flush=True)
    try:
        while not stop.is_set():
            executor.spin_once(timeout_sec=0.1)
        # Messages already delivered to the subscriptions still get written.
        for _ in range(10):
            executor.spin_once(timeout_sec=0.02)
    finally:
        recorder.close()
        bag.close()
        node.destroy_node()
        rclpy.try_shutdown()
    counts = ', '.join(f'{topic} {count}' for topic, count in bag.counts.items())
    print(f'[record] closed {args.output}: {sum(bag.counts.values())} messages; {counts}',
          flush=True)
    missing = recorder.missing_topics()
    if missing:
        print(f'[record] never seen: {", ".join(missing)}', flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
