# SPDX-License-Identifier: Apache-2.0
"""/tf_static of converted bags: the KITTI chain, latched, the type ROS tools read."""
from pathlib import Path

import numpy as np
import pytest
from rosbags.rosbag2 import Reader
from safedrive_bag_tools.frames import (CameraMount, quaternion_to_rotation,
                                        read_rigid_calibration, read_velo_to_cam,
                                        rotation_to_quaternion, static_transforms,
                                        transform_points, velodyne_to_vehicle)
from safedrive_bag_tools.kitti2bag import ConversionOptions, convert_drive
from safedrive_bag_tools.messages import deserialize, monocular_projection
from safedrive_common.bag_types import typestore
from safedrive_common.kitti import read_raw_camera_calibration

# `ros2 topic info -v /tf` of ROS 2 Jazzy's robot_state_publisher shows this hash.
ROS_TFMESSAGE_HASH = 'RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087'


@pytest.fixture(scope='module')
def bag(drive_0002, tmp_path_factory):
    bag = tmp_path_factory.mktemp('tf') / 'drive_0002'
    convert_drive(drive_0002, bag, ConversionOptions(progress=False))
    return bag


def chain(msg):
    """{child: (parent, 4x4)} of a TFMessage."""
    edges = {}
    for t in msg.transforms:
        matrix = np.eye(4)
        r, v = t.transform.rotation, t.transform.translation
        matrix[:3, :3] = quaternion_to_rotation([r.x, r.y, r.z, r.w])
        matrix[:3, 3] = [v.x, v.y, v.z]
        edges[t.child_frame_id] = (t.header.frame_id, matrix)
    return edges


def to_root(edges, frame):
    matrix = np.eye(4)
    while frame in edges:
        frame, edge = edges[frame]
        matrix = edge @ matrix
    return frame, matrix


def test_tf_static_is_one_latched_message_with_the_kitti_chain(bag, drive_0002):
    with Reader(bag) as reader:
        [connection] = [c for c in reader.connections if c.topic == '/tf_static']
        [(_, _, data)] = list(reader.messages(connections=[connection]))
    assert connection.msgtype == 'tf2_msgs/msg/TFMessage'
    [qos] = connection.ext.offered_qos_profiles
    assert (qos.durability.name, qos.reliability.name, qos.depth) == (
        'TRANSIENT_LOCAL', 'RELIABLE', 1)
    edges = chain(deserialize(data, connection.msgtype))
    assert {child: parent for child, (parent, _) in edges.items()} == {
        'camera_optical_frame': 'base_link', 'velodyne': 'camera_optical_frame',
        'imu': 'velodyne', 'gps': 'imu'}
    # Velodyne points reach base_link as the ground truth boxes do (velodyne_to_vehicle).
    day = drive_0002.parent
    camera = read_raw_camera_calibration(day / 'calib_cam_to_cam.txt')
    expected = velodyne_to_vehicle(read_velo_to_cam(day / 'calib_velo_to_cam.txt'), camera)
    root, velodyne = to_root(edges, 'velodyne')
    points = [[0, 0, 0], [10, 2, -1.7], [-5, -3, 1]]
    assert root == 'base_link'
    assert np.allclose(transform_points(velodyne, points), transform_points(expected, points),
                       atol=1e-4)
    # KITTI setup: velodyne 1.73 m above the road, camera 0.27 m ahead of it (README).
    assert transform_points(velodyne, [[0, 0, 0]])[0, 2] == pytest.approx(1.73, abs=0.03)
    imu = read_rigid_calibration(day / 'calib_imu_to_velo.txt')
    assert np.allclose(to_root(edges, 'imu')[1], expected @ imu, atol=1e-4)


def test_quaternions_round_trip_and_survive_nearly_orthonormal_input():
    rng = np.random.default_rng(3)
    for _ in range(50):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        R = quaternion_to_rotation(q)
        assert np.allclose(quaternion_to_rotation(rotation_to_quaternion(R)), R, atol=1e-12)
        noisy = R + rng.normal(scale=1e-7, size=(3, 3))
        assert np.linalg.norm(rotation_to_quaternion(noisy)) == pytest.approx(1.0)
    mount = CameraMount().camera_to_vehicle()
    assert np.allclose(quaternion_to_rotation(rotation_to_quaternion(mount[:3, :3])),
                       mount[:3, :3])


def test_chain_without_velodyne_calibration_is_the_mount_only():
    edges = static_transforms(None)
    assert [(p, c) for p, c, _ in edges] == [('base_link', 'camera_optical_frame')]


def test_tfmessage_has_the_ros_type_hash():
    """Foxglove and ROS tools match /tf by type name and hash: both must be ROS's."""
    from rclpy.type_hash import TypeHash  # noqa: F401  (the rclpy of the venv)
    from tf2_msgs.msg import TFMessage
    import json
    import tf2_msgs

    assert typestore().hash_rihs01('tf2_msgs/msg/TFMessage') == ROS_TFMESSAGE_HASH
    share = Path(tf2_msgs.__file__).resolve()
    descriptions = [p for p in share.parents[4].glob('share/tf2_msgs/msg/TFMessage.json')]
    assert descriptions, f'no share/tf2_msgs/msg/TFMessage.json near {share}'
    generated = json.loads(descriptions[0].read_text())
    assert generated['type_hashes'][0]['hash_string'] == ROS_TFMESSAGE_HASH
    assert TFMessage.__name__ == 'TFMessage'


def test_monocular_camera_info_keeps_the_road_geometry_of_ranging(kitti_dir):
    """Ranging places the optical centre at the mount, so P[:, 3] = 0 changes no range."""
    from safedrive_ranging.camera_model import CameraModel

    camera = read_raw_camera_calibration(
        kitti_dir / 'raw' / '2011_09_26' / 'calib_cam_to_cam.txt')
    kitti = CameraModel(camera.P_rect)
    monocular = CameraModel(monocular_projection(camera.P_rect))
    road = np.array([[5.0, 0.0], [20.0, -3.0], [40.0, 4.0]])
    assert np.allclose(kitti.road_to_pixel(road), monocular.road_to_pixel(road), atol=1e-9)
