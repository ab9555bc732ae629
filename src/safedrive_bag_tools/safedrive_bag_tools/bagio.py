# SPDX-License-Identifier: Apache-2.0
"""Writing rosbag2 MCAP bags safely, and the QoS each topic is offered with.

A bag is written in a hidden temporary folder beside the target and only renamed to the
target name once metadata.yaml and the MCAP summary are complete. A crash or an error
leaves no folder that looks like a finished bag, and never touches an existing one.
"""
import copy
import os
from pathlib import Path
import shutil

from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness,
                                QosReliability, QosTime)
from rosbags.rosbag2 import StoragePlugin, Writer
from safedrive_common.bag_types import typestore

IMAGE_TYPES = ('sensor_msgs/msg/Image', 'sensor_msgs/msg/CompressedImage',
               'sensor_msgs/msg/PointCloud2')


TF_STATIC_TOPIC = '/tf_static'


class BagExistsError(FileExistsError):
    """The output bag folder exists already."""


def static_tf_qos():
    """/tf_static as tf2_ros's StaticTransformBroadcaster offers it: latched, depth 1."""
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    return QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)


def publisher_qos(msgtype, topic=None):
    """rclpy QoS for a topic with no QoS of its own in the bag (written by the converter,
    or an old bag): images depth-1 reliable, /tf_static latched, others reliable."""
    from safedrive_common import qos
    if topic == TF_STATIC_TOPIC:
        return static_tf_qos()
    return qos.IMAGE_PUBLISHER_QOS if msgtype in IMAGE_TYPES else qos.STATE_PUBLISHER_QOS


NEVER = QosTime(sec=0x7FFFFFFF, nsec=0xFFFFFFFF)   # rosbag2's "infinite" duration
_INFINITE_NS = 0x7FFFFFFF * 1_000_000_000          # rmw reports larger as infinite


def _bag_time(duration):
    """rclpy Duration -> rosbags QosTime (0 and infinite: NEVER, as rosbag2 writes)."""
    ns = int(duration.nanoseconds)
    if ns <= 0 or ns >= _INFINITE_NS:
        return NEVER
    return QosTime(sec=ns // 1_000_000_000, nsec=ns % 1_000_000_000)


def _duration(bag_time):
    """rosbags QosTime -> rclpy Duration, or None for NEVER / zero (the rmw default)."""
    from rclpy.duration import Duration
    if bag_time is None or (bag_time.sec, bag_time.nsec) in ((NEVER.sec, NEVER.nsec), (0, 0)):
        return None
    return Duration(seconds=int(bag_time.sec), nanoseconds=int(bag_time.nsec))


def to_bag_qos(profile):
    """rclpy QoSProfile -> rosbags Qos, for the offered_qos_profiles of the metadata
    (deadline, lifespan and liveliness too: a consumer asking for a deadline matches only
    a publisher offering one)."""
    return Qos(
        history=QosHistory[profile.history.name], depth=int(profile.depth),
        reliability=QosReliability[profile.reliability.name],
        durability=QosDurability[profile.durability.name],
        deadline=_bag_time(profile.deadline), lifespan=_bag_time(profile.lifespan),
        liveliness=QosLiveliness[profile.liveliness.name],
        liveliness_lease_duration=_bag_time(profile.liveliness_lease_duration),
        avoid_ros_namespace_conventions=bool(profile.avoid_ros_namespace_conventions))


def from_bag_qos(profiles, msgtype, topic):
    """The rclpy QoS to replay a topic with: what its publishers offered when recorded.

    rosbag2 stores one profile per publisher; like `ros2 bag play`, the topic is reliable
    only if all were, transient local only if all were. History, depth, deadline, lifespan
    and liveliness come from the first profile (publisher_qos() when the bag has none).
    """
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, LivelinessPolicy, ReliabilityPolicy
    profile = copy.copy(publisher_qos(msgtype, topic))   # never change the shared constants
    profiles = list(profiles or ())
    if not profiles:
        return profile
    reliabilities = {p.reliability.name for p in profiles}
    durabilities = {p.durability.name for p in profiles}
    if reliabilities <= {'RELIABLE', 'BEST_EFFORT'}:
        profile.reliability = ReliabilityPolicy.RELIABLE if reliabilities == {'RELIABLE'} \
            else ReliabilityPolicy.BEST_EFFORT
    if durabilities <= {'VOLATILE', 'TRANSIENT_LOCAL'}:
        profile.durability = DurabilityPolicy.TRANSIENT_LOCAL \
            if durabilities == {'TRANSIENT_LOCAL'} else DurabilityPolicy.VOLATILE
    first = profiles[0]
    for name in ('deadline', 'lifespan', 'liveliness_lease_duration'):
        duration = _duration(getattr(first, name, None))
        if duration is not None:
            setattr(profile, name, duration)
    if first.liveliness.name in ('AUTOMATIC', 'MANUAL_BY_TOPIC'):
        profile.liveliness = LivelinessPolicy[first.liveliness.name]
    if first.history.name == 'KEEP_ALL':
        profile.history = HistoryPolicy.KEEP_ALL
    elif first.history.name == 'KEEP_LAST' and first.depth > 0:
        profile.history, profile.depth = HistoryPolicy.KEEP_LAST, int(first.depth)
    return profile


class AtomicBagWriter:
    """rosbag2 (MCAP storage, CDR) writer that appears at `path` only when complete.

    with AtomicBagWriter(path) as bag:
        bag.write('/topic', 'std_msgs/msg/String', stamp_ns, cdr_bytes)
    """

    def __init__(self, path, overwrite=False):
        self.path = Path(path).resolve()
        if self.path.exists() and not overwrite:
            raise BagExistsError(f'{self.path} exists already; choose another output '
                                 'folder or pass --overwrite')
        self.overwrite = overwrite
        self._staging = self.path.parent / f'.{self.path.name}.partial-{os.getpid()}'
        self._writer = None
        self._connections = {}
        self.counts = {}

    def __enter__(self):
        return self.open()

    def open(self):
        self.path.parent.mkdir(parents=True, exist_ok=True)
        if self._staging.exists():
            shutil.rmtree(self._staging)
        self._staging.mkdir()
        # The inner folder already has the final name: the .mcap inside is named after it.
        self._writer = Writer(self._staging / self.path.name, version=9,
                              storage_plugin=StoragePlugin.MCAP)
        self._writer.open()
        return self

    def __exit__(self, exc_type, exc, traceback):
        if exc_type is None:
            self.close()
        else:
            self.abort()
        return False

    def set_custom_data(self, key, value):
        self._writer.set_custom_data(key, str(value))

    def add_topic(self, topic, msgtype, qos_profiles=None):
        """Add a topic once; qos_profiles: the QoS its publishers offer (one or a list of
        rclpy QoSProfile or rosbags Qos, as rosbag2 stores them), default publisher_qos()."""
        if topic not in self._connections:
            if qos_profiles is None:
                qos_profiles = [publisher_qos(msgtype, topic)]
            elif not isinstance(qos_profiles, (list, tuple)):
                qos_profiles = [qos_profiles]
            self._connections[topic] = self._writer.add_connection(
                topic, msgtype, typestore=typestore(), serialization_format='cdr',
                offered_qos_profiles=[p if isinstance(p, Qos) else to_bag_qos(p)
                                      for p in qos_profiles])
            self.counts[topic] = 0
        return self._connections[topic]

    def write(self, topic, msgtype, stamp_ns, data):
        connection = self.add_topic(topic, msgtype)
        self._writer.write(connection, int(stamp_ns), data)
        self.counts[topic] += 1

    def close(self):
        """Finish the bag and move it into place (replacing an old one if allowed)."""
        self._writer.close()
        finished = self._staging / self.path.name
        if self.path.exists() and self.overwrite:
            old = self._staging / f'{self.path.name}.old'
            os.replace(self.path, old)
        os.replace(finished, self.path)
        shutil.rmtree(self._staging, ignore_errors=True)

    def abort(self):
        try:
            self._writer.abort()
        finally:
            shutil.rmtree(self._staging, ignore_errors=True)


def filtered_copy(source, target, exclude):
    """Copy bag `source` to `target` without the topics in `exclude` (MCAP, offered QoS
    and custom data kept); returns {topic: messages copied}."""
    from rosbags.rosbag2 import Reader
    from safedrive_bag_tools.ros_types import ensure_type
    import yaml

    exclude = set(exclude)
    metadata = yaml.safe_load((Path(source) / 'metadata.yaml').read_text())
    custom = metadata.get('rosbag2_bagfile_information', {}).get('custom_data') or {}
    with Reader(source) as reader:
        missing = sorted(exclude - {c.topic for c in reader.connections})
        if missing:
            raise ValueError(f'{source}: no topic {", ".join(missing)} to leave out')
        kept = [c for c in reader.connections if c.topic not in exclude]
        with AtomicBagWriter(target, overwrite=True) as bag:
            for key, value in custom.items():
                bag.set_custom_data(key, value)
            for connection in kept:
                ensure_type(connection.msgtype)
                bag.add_topic(connection.topic, connection.msgtype,
                              list(connection.ext.offered_qos_profiles) or None)
            for connection, stamp, data in reader.messages(connections=kept):
                bag.write(connection.topic, connection.msgtype, stamp, data)
    return dict(bag.counts)
