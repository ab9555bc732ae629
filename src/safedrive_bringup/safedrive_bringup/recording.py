# SPDX-License-Identifier: Apache-2.0
"""Read a recorded run of the graph (rosbag2 + MCAP) into per-topic, per-stamp tables.

Every message of the graph carries the stamp of the camera image it came from, so one
frame's image, detections, ranged objects, tracks and danger line up by header stamp.
The recorder's receive time of each message (the bag's log time) gives when each stage's
output appeared; differences between them are the stage latencies, all on one clock.
"""
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path

from safedrive_common.bag_types import typestore
from safedrive_common.image import image_to_rgb
from safedrive_common.stamps import stamp_to_ns

TOPICS = {
    'image': '/camera/image_raw',
    'detections': '/detections',
    'ranged': '/ranged_objects',
    'tracks': '/tracks',
    'danger': '/danger',
    'eba': '/eba/request',
    'twist': '/vehicle/twist',
    'egomotion': '/egomotion',          # safedrive_egomotion (camera-only graph)
}
STAGE_CHAIN = ('image', 'detections', 'ranged', 'tracks', 'danger')


@dataclass
class Recording:
    """Messages of a recorded run. `received[kind][stamp_ns]` = first log time (ns)."""

    path: Path
    received: dict = field(default_factory=lambda: defaultdict(dict))
    messages: dict = field(default_factory=lambda: defaultdict(dict))
    eba: list = field(default_factory=list)   # (log_ns, msg)
    counts: dict = field(default_factory=dict)
    # The danger node's 'no tracks' watchdog messages answer no frame: they are kept apart
    # (on a replay's /clock one can carry the stamp of the image just played).
    watchdog: list = field(default_factory=list)   # (log_ns, Danger msg)
    # stamp_counts[kind][stamp_ns]: messages with that stamp (one per frame's answer).
    stamp_counts: dict = field(default_factory=lambda: defaultdict(lambda: defaultdict(int)))

    @property
    def image_stamps(self):
        return sorted(self.received['image'])

    def danger_frames(self):
        """(stamp_ns, Danger msg) in stamp order."""
        return sorted(self.messages['danger'].items())


def is_watchdog(danger):
    """A /danger the node's watchdog sent because no tracks arrived (not a frame's answer)."""
    return (danger is not None and not danger.valid
            and danger.invalid_reason.startswith('no tracks'))


def read_recording(bag_path, keep=('detections', 'ranged', 'tracks', 'danger'), images=False,
                   publish_log=None):
    """Load a recorded bag. Images are only timed unless `images` (they are large).

    `publish_log` (the player's --publish-log CSV) gives the images' publish times instead,
    for a recording made without the images.
    """
    from rosbags.highlevel import AnyReader

    bag_path = Path(bag_path)
    by_topic = {topic: kind for kind, topic in TOPICS.items()}
    recording = Recording(bag_path)
    with AnyReader([bag_path], default_typestore=typestore()) as reader:
        connections = [c for c in reader.connections if c.topic in by_topic]
        for connection, log_ns, raw in reader.messages(connections=connections):
            kind = by_topic[connection.topic]
            recording.counts[kind] = recording.counts.get(kind, 0) + 1
            msg = reader.deserialize(raw, connection.msgtype)
            if kind == 'eba':
                recording.eba.append((log_ns, msg))
                continue
            stamp = stamp_to_ns(msg.header.stamp)
            if kind == 'danger' and is_watchdog(msg):
                recording.watchdog.append((log_ns, msg))   # not a frame's answer
                continue
            recording.stamp_counts[kind][stamp] += 1
            recording.received[kind].setdefault(stamp, log_ns)
            if kind in keep or (kind == 'image' and images):
                recording.messages[kind].setdefault(stamp, msg)
    if publish_log is not None:
        for line in Path(publish_log).read_text().splitlines():
            topic, stamp, published_ns = line.split(',')
            if topic == TOPICS['image']:
                recording.received['image'].setdefault(int(stamp), int(published_ns))
    return recording


def iter_images(bag_path):
    """(stamp_ns, rgb array) of the recorded camera images, in log order."""
    from rosbags.highlevel import AnyReader

    with AnyReader([Path(bag_path)], default_typestore=typestore()) as reader:
        connections = [c for c in reader.connections if c.topic == TOPICS['image']]
        for connection, _, raw in reader.messages(connections=connections):
            msg = reader.deserialize(raw, connection.msgtype)
            yield stamp_to_ns(msg.header.stamp), image_to_rgb(msg)


def bag_custom_data(bag_path):
    """The safedrive.* notes kitti2bag wrote into the bag's metadata ({} when none)."""
    import yaml

    metadata = Path(bag_path) / 'metadata.yaml'
    if not metadata.is_file():
        return {}
    info = yaml.safe_load(metadata.read_text()).get('rosbag2_bagfile_information', {})
    return dict(info.get('custom_data') or {})


def source_image_stamps(bag_path):
    """Header stamps (ns) of the camera frames in the bag that was played."""
    from rosbags.highlevel import AnyReader

    topics = (TOPICS['image'], TOPICS['image'] + '/compressed')
    with AnyReader([Path(bag_path)], default_typestore=typestore()) as reader:
        connections = [c for c in reader.connections if c.topic in topics]
        return sorted(stamp_to_ns(reader.deserialize(raw, c.msgtype).header.stamp)
                      for c, _, raw in reader.messages(connections=connections))
