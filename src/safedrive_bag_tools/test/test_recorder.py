# SPDX-License-Identifier: Apache-2.0
"""safedrive-record in its own process, fed by the player API in this process."""
import signal
import time

import pytest
import rclpy
from rclpy.duration import Duration
from rosbags.rosbag2 import Reader
from safedrive_bag_tools.player import BagPlayer, PlayOptions
from safedrive_common.testing import ManagedProcess, venv_script
import yaml


def bag_messages(bag):
    """{topic: [cdr bytes, ...]} in bag order, and {topic: type}."""
    topics, types = {}, {}
    with Reader(bag) as reader:
        for connection, _, data in reader.messages():
            topics.setdefault(connection.topic, []).append(bytes(data))
            types[connection.topic] = connection.msgtype
    return topics, types


@pytest.fixture
def player_node():
    context = rclpy.Context()
    context.init()
    node = rclpy.create_node('bag_tools_test_player', context=context)
    yield node
    node.destroy_node()
    context.try_shutdown()


def record(bag, *args):
    return ManagedProcess([venv_script('safedrive-record'), '-o', str(bag), *args],
                          name='record')


def stop(process, signum):
    process.process.send_signal(signum)
    return process.process.wait(30)


def test_record_all_then_read_back_equals_what_was_played(bag_0002, player_node, tmp_path):
    played, types = bag_messages(bag_0002)
    out = tmp_path / 'recorded'
    with record(out, '--all', '--discovery-period', '0.5') as recorder:
        recorder.wait_for_line('recording to')
        # The topics appear only now: the recorder must discover them.
        player = BagPlayer(player_node, bag_0002, PlayOptions(wait_for_subscribers_s=20))
        summary = player.play()
        player.close()
        assert not summary.unmatched_topics, recorder.output()
        assert stop(recorder, signal.SIGTERM) == 0, recorder.output()
    print(summary.format())
    assert 'closed' in recorder.output()
    recorded, recorded_types = bag_messages(out)
    assert recorded_types == types
    for topic, messages in played.items():
        assert recorded[topic] == messages, f'{topic}: recorded differs from played'
    metadata = yaml.safe_load((out / 'metadata.yaml').read_text())
    info = metadata['rosbag2_bagfile_information']
    assert info['storage_identifier'] == 'mcap'
    assert info['message_count'] == sum(len(m) for m in played.values())
    qos = {t['topic_metadata']['name']: t['topic_metadata']['offered_qos_profiles'][0]
           for t in info['topics_with_message_count']}
    # What discovery tells of the publishers (depth is not part of it, as in rosbag2).
    assert {q['reliability'] for q in qos.values()} == {'reliable'}
    assert {t: q['durability'] for t, q in qos.items()} == {
        t: 'transient_local' if t == '/tf_static' else 'volatile' for t in played}
    assert not list(tmp_path.glob('.*')), 'staging folder left behind'


def test_named_topics_only_and_sigint_closes_the_bag(bag_0002, player_node, tmp_path):
    played, _ = bag_messages(bag_0002)
    out = tmp_path / 'twist_only'
    with record(out, '/vehicle/twist', '/not/published') as recorder:
        recorder.wait_for_line('recording to')
        options = PlayOptions(wait_for_subscribers_s=20, wait_topics=['/vehicle/twist'])
        player = BagPlayer(player_node, bag_0002, options)
        player.play()
        player.close()
        assert stop(recorder, signal.SIGINT) == 0, recorder.output()
    assert 'never seen: /not/published' in recorder.output()
    recorded, _ = bag_messages(out)
    assert recorded == {'/vehicle/twist': played['/vehicle/twist']}


def test_existing_output_is_refused(bag_0002):
    with record(bag_0002, '--all') as recorder:
        assert recorder.process.wait(30) == 2
    assert 'exists already' in recorder.output()


def test_all_but_excluded_topics(bag_0002, player_node, tmp_path):
    played, _ = bag_messages(bag_0002)
    out = tmp_path / 'no_images'
    with record(out, '--all', '--exclude', '/camera/image_raw') as recorder:
        recorder.wait_for_line('recording to')
        player = BagPlayer(player_node, bag_0002, PlayOptions(wait_for_subscribers_s=20))
        player.play()
        player.close()
        assert stop(recorder, signal.SIGINT) == 0, recorder.output()
    recorded, _ = bag_messages(out)
    assert '/camera/image_raw' in played and '/camera/image_raw' not in recorded
    assert recorded == {t: m for t, m in played.items() if t != '/camera/image_raw'}


def test_offered_qos_is_the_publishers_even_when_it_came_after_the_subscription(
        player_node, tmp_path):
    """A topic seen first with only a subscriber (an input waiting for its player) is
    recorded with the QoS its publisher offers later, not the recorder's own."""
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from std_msgs.msg import String

    player_node.create_subscription(String, '/late', lambda _: None, 10)
    out = tmp_path / 'late'
    with record(out, '/late', '--discovery-period', '0.2') as recorder:
        recorder.wait_for_line('subscribed /late')
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL,
                             deadline=Duration(seconds=0.5))
        publisher = player_node.create_publisher(String, '/late', latched)
        deadline = time.monotonic() + 20
        while publisher.get_subscription_count() < 2 and time.monotonic() < deadline:
            time.sleep(0.05)
        for _ in range(5):   # the reader side may still be matching the first one
            publisher.publish(String(data='hello'))
            time.sleep(0.3)
        assert stop(recorder, signal.SIGINT) == 0, recorder.output()
    with Reader(out) as reader:
        [connection] = reader.connections
        assert [bytes(d) for _, _, d in reader.messages()] != []
    [offered] = connection.ext.offered_qos_profiles
    assert (offered.reliability.name, offered.durability.name) == (
        'RELIABLE', 'TRANSIENT_LOCAL')
    assert (offered.deadline.sec, offered.deadline.nsec) == (0, 500_000_000)


def test_bag_qos_round_trips_what_a_consumer_can_ask_for():
    from rclpy.qos import (DurabilityPolicy, LivelinessPolicy, QoSProfile,
                           ReliabilityPolicy)
    from safedrive_bag_tools.bagio import from_bag_qos, NEVER, to_bag_qos

    offered = QoSProfile(depth=3, reliability=ReliabilityPolicy.BEST_EFFORT,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL,
                         deadline=Duration(seconds=0.25), lifespan=Duration(seconds=2),
                         liveliness=LivelinessPolicy.AUTOMATIC,
                         liveliness_lease_duration=Duration(seconds=1))
    replayed = from_bag_qos([to_bag_qos(offered)], 'std_msgs/msg/String', '/x')
    for name in ('depth', 'reliability', 'durability', 'deadline', 'lifespan', 'liveliness',
                 'liveliness_lease_duration'):
        assert getattr(replayed, name) == getattr(offered, name), name
    default = to_bag_qos(QoSProfile(depth=1))
    assert default.deadline == default.lifespan == NEVER   # as rosbag2 writes "infinite"
    assert from_bag_qos([default], 'std_msgs/msg/String', '/x').deadline.nanoseconds == 0


def test_filtered_copy_leaves_topics_out_and_keeps_the_rest(bag_0002, tmp_path):
    from safedrive_bag_tools.bagio import filtered_copy

    played, types = bag_messages(bag_0002)
    counts = filtered_copy(bag_0002, tmp_path / 'copy', ['/vehicle/twist'])
    copied, copied_types = bag_messages(tmp_path / 'copy')
    assert copied == {t: m for t, m in played.items() if t != '/vehicle/twist'}
    assert counts == {t: len(m) for t, m in copied.items()}
    with Reader(bag_0002) as source, Reader(tmp_path / 'copy') as copy:
        qos = {c.topic: c.ext.offered_qos_profiles for c in source.connections}
        assert {c.topic: c.ext.offered_qos_profiles for c in copy.connections} == {
            t: q for t, q in qos.items() if t != '/vehicle/twist'}
    metadata = yaml.safe_load((tmp_path / 'copy' / 'metadata.yaml').read_text())
    assert 'safedrive.ego_speed_source' in metadata['rosbag2_bagfile_information'][
        'custom_data']
    with pytest.raises(ValueError, match='no topic /nope to leave out'):
        filtered_copy(bag_0002, tmp_path / 'copy2', ['/nope'])
