# SPDX-License-Identifier: Apache-2.0
"""Convert real drive 0002 and read it back with rosbags and with mcap + mcap-ros2-support."""
from pathlib import Path

import cv2
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from safedrive_bag_tools import kitti2bag
from safedrive_bag_tools.kitti2bag import ConversionOptions, convert_drive
from safedrive_bag_tools.kitti_raw import NOMINAL_PERIOD_S, parse_timestamp
from safedrive_common.bag_types import typestore
import yaml


def read_bag(bag):
    """{topic: [(log time, message), ...]} through rosbags."""
    topics = {}
    with AnyReader([Path(bag)], default_typestore=typestore()) as reader:
        for connection, stamp, data in reader.messages():
            topics.setdefault(connection.topic, []).append(
                (stamp, reader.deserialize(data, connection.msgtype)))
    return topics


def custom_data(bag):
    metadata = yaml.safe_load((Path(bag) / 'metadata.yaml').read_text())
    return metadata['rosbag2_bagfile_information']['custom_data']


def stamp_ns(msg):
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def text_lines(path):
    return path.read_text().splitlines()


def calib_values(path, key):
    for line in text_lines(path):
        if line.startswith(key + ':'):
            return np.array([float(v) for v in line.split(':', 1)[1].split()])
    raise KeyError(key)


@pytest.fixture(scope='module')
def lidar_bag(drive_0002, tmp_path_factory):
    bag = tmp_path_factory.mktemp('conv') / 'drive_0002_lidar'
    report = convert_drive(drive_0002, bag, ConversionOptions(lidar=True, progress=False))
    print(f'drive 0002 with lidar: {report.frames_per_second:.1f} frames/s, '
          f'{sum(f.stat().st_size for f in bag.iterdir()) / 1e6:.1f} MB')
    return bag


def test_layout_is_rosbag2_with_one_mcap(lidar_bag):
    files = sorted(p.name for p in lidar_bag.iterdir())
    assert files == ['drive_0002_lidar.mcap', 'metadata.yaml']
    info = yaml.safe_load((lidar_bag / 'metadata.yaml').read_text())[
        'rosbag2_bagfile_information']
    assert info['storage_identifier'] == 'mcap'
    assert info['relative_file_paths'] == ['drive_0002_lidar.mcap']
    counts = {t['topic_metadata']['name']: t['message_count']
              for t in info['topics_with_message_count']}
    assert counts == {'/camera/image_raw': 10, '/camera/camera_info': 10,
                      '/vehicle/twist': 10, '/vehicle/fix': 10, '/velodyne/points': 10,
                      '/tf_static': 1}
    assert not list(lidar_bag.parent.glob('.*partial*')), 'staging folder left behind'


def test_images_equal_the_pngs_with_their_timestamps(lidar_bag, drive_0002):
    images = read_bag(lidar_bag)['/camera/image_raw']
    stamps = [parse_timestamp(line) for line in
              text_lines(drive_0002 / 'image_02' / 'timestamps.txt')[:10]]
    for frame, (log_time, msg) in enumerate(images):
        png = cv2.imread(str(drive_0002 / 'image_02' / 'data' / f'{frame:010d}.png'))
        assert (msg.height, msg.width, msg.encoding, msg.step) == (375, 1242, 'rgb8', 3726)
        pixels = np.asarray(msg.data).reshape(375, 1242, 3)
        assert np.array_equal(pixels, png[..., ::-1]), f'frame {frame} pixels differ'
        assert stamp_ns(msg) == stamps[frame] == log_time
        assert msg.header.frame_id == 'camera_optical_frame'


def test_camera_info_is_the_calibration(lidar_bag, drive_0002):
    calib = drive_0002.parent / 'calib_cam_to_cam.txt'
    P = calib_values(calib, 'P_rect_02').reshape(3, 4)
    monocular = np.column_stack([P[:, :3], np.zeros(3)])   # Tx = Ty = 0: offset in TF
    for _, info in read_bag(lidar_bag)['/camera/camera_info']:
        assert np.array_equal(info.p, monocular.reshape(-1))
        assert np.array_equal(info.r, np.eye(3).reshape(-1))
        assert np.array_equal(info.k, P[:, :3].reshape(-1))
        assert not np.any(info.d) and (info.width, info.height) == (1242, 375)
        assert info.header.frame_id == 'camera_optical_frame'


def test_twist_and_fix_equal_oxts_at_oxts_stamps(lidar_bag, drive_0002):
    topics = read_bag(lidar_bag)
    stamps = [parse_timestamp(line)
              for line in text_lines(drive_0002 / 'oxts' / 'timestamps.txt')[:10]]
    for frame, ((_, twist), (_, fix)) in enumerate(zip(topics['/vehicle/twist'],
                                                       topics['/vehicle/fix'])):
        oxts = [float(v) for v in
                (drive_0002 / 'oxts' / 'data' / f'{frame:010d}.txt').read_text().split()]
        # README order: vf vl vu at 8, 9, 10; wf wl wu at 20, 21, 22; lat lon alt at 0-2.
        linear, angular = twist.twist.linear, twist.twist.angular
        assert (linear.x, linear.y, linear.z) == tuple(oxts[8:11])
        assert (angular.x, angular.y, angular.z) == tuple(oxts[20:23])
        assert (fix.latitude, fix.longitude, fix.altitude) == tuple(oxts[0:3])
        assert stamp_ns(twist) == stamp_ns(fix) == stamps[frame]
        assert twist.header.frame_id == 'base_link'


def test_point_clouds_hold_the_scans(lidar_bag, drive_0002):
    for frame, (_, cloud) in enumerate(read_bag(lidar_bag)['/velodyne/points']):
        scan = np.fromfile(drive_0002 / 'velodyne_points' / 'data' / f'{frame:010d}.bin',
                           dtype=np.float32)
        assert [f.name for f in cloud.fields] == ['x', 'y', 'z', 'intensity']
        assert cloud.width * cloud.point_step == len(cloud.data) == scan.nbytes
        assert np.array_equal(np.asarray(cloud.data).view(np.float32), scan)


def test_mcap_reader_decodes_with_the_embedded_schemas(lidar_bag, drive_0002):
    """mcap + mcap-ros2-support know nothing of rosbags: they use the bag's own schemas."""
    with open(lidar_bag / 'drive_0002_lidar.mcap', 'rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        assert {s.encoding for s in summary.schemas.values()} == {'ros2msg'}
        assert {c.message_encoding for c in summary.channels.values()} == {'cdr'}
        decoded = {}
        for _, channel, _, msg in reader.iter_decoded_messages():
            decoded.setdefault(channel.topic, []).append(msg)
    first = decoded['/camera/image_raw'][0]
    png = cv2.imread(str(drive_0002 / 'image_02' / 'data' / '0000000000.png'))
    assert np.array_equal(np.frombuffer(bytes(first.data), np.uint8).reshape(375, 1242, 3),
                          png[..., ::-1])
    P = calib_values(drive_0002.parent / 'calib_cam_to_cam.txt', 'P_rect_02').reshape(3, 4)
    assert np.array_equal(np.array(decoded['/camera/camera_info'][3].p).reshape(3, 4)[:, :3],
                          P[:, :3])
    assert [t.child_frame_id for t in decoded['/tf_static'][0].transforms] == [
        'camera_optical_frame', 'velodyne', 'imu', 'gps']
    vf = float((drive_0002 / 'oxts' / 'data' / '0000000005.txt').read_text().split()[8])
    assert decoded['/vehicle/twist'][5].twist.linear.x == vf
    assert len(decoded['/velodyne/points']) == 10


def test_png_compression_keeps_the_original_files(drive_0002, tmp_path):
    bag = tmp_path / 'png'
    convert_drive(drive_0002, bag, ConversionOptions(compress='png', progress=False))
    images = read_bag(bag)['/camera/image_raw/compressed']
    assert len(images) == 10
    for frame, (_, msg) in enumerate(images):
        original = (drive_0002 / 'image_02' / 'data' / f'{frame:010d}.png').read_bytes()
        assert bytes(msg.data) == original and msg.format == 'png'


def test_jpeg_compression_is_close_to_the_pngs(drive_0002, tmp_path):
    bag = tmp_path / 'jpeg'
    convert_drive(drive_0002, bag, ConversionOptions(compress='jpeg', progress=False))
    images = read_bag(bag)['/camera/image_raw/compressed']
    _, msg = images[4]
    assert msg.format == 'jpeg'
    decoded = cv2.imdecode(np.asarray(msg.data, np.uint8), cv2.IMREAD_COLOR)
    png = cv2.imread(str(drive_0002 / 'image_02' / 'data' / '0000000004.png'))
    psnr = 10 * np.log10(255 ** 2 / np.mean((decoded.astype(float) - png) ** 2))
    print(f'JPEG quality 90: PSNR {psnr:.1f} dB against the PNG')
    # KITTI frames are noisy: q90 gives about 29 dB; swapped colour channels give < 20 dB.
    assert psnr > 26.0


def test_missing_timestamps_and_oxts_fall_back_visibly(drive_copy, tmp_path, caplog):
    drive = drive_copy(skip=('image_02/timestamps.txt', 'oxts'))
    bag = tmp_path / 'constant'
    with caplog.at_level('WARNING', logger='safedrive.kitti2bag'):
        convert_drive(drive, bag, ConversionOptions(ego_speed_mps=3.5, progress=False))
    assert 'nominal stamps' in caplog.text
    topics = read_bag(bag)
    assert '/vehicle/fix' not in topics
    stamps = [stamp_ns(msg) for _, msg in topics['/camera/image_raw']]
    assert np.allclose(np.diff(stamps) * 1e-9, NOMINAL_PERIOD_S)
    assert stamps[0] == parse_timestamp('2011-09-26 00:00:00')
    assert [m.twist.linear.x for _, m in topics['/vehicle/twist']] == [3.5] * 10
    data = custom_data(bag)
    assert data['safedrive.ego_speed_source'].startswith('constant: 3.5 m/s')
    assert data['safedrive.stamps'].startswith('nominal')


def test_no_ego_speed_source_means_no_twist_and_a_warning(drive_copy, tmp_path, caplog):
    drive = drive_copy(skip=('oxts',))
    bag = tmp_path / 'none'
    with caplog.at_level('WARNING', logger='safedrive.kitti2bag'):
        convert_drive(drive, bag, ConversionOptions(progress=False))
    assert '/vehicle/twist is NOT written' in caplog.text
    assert '/vehicle/twist' not in read_bag(bag)
    assert custom_data(bag)['safedrive.ego_speed_source'].startswith('none')


def test_lidar_ego_speed_is_recorded_as_derived(drive_copy, tmp_path):
    drive = drive_copy(skip=('oxts',))
    bag = tmp_path / 'lidar'
    convert_drive(drive, bag, ConversionOptions(ego_speed_from='lidar', progress=False))
    twists = read_bag(bag)['/vehicle/twist']
    assert len(twists) == 10
    assert custom_data(bag)['safedrive.ego_speed_source'].startswith('lidar')
    # Stamped like the scans they come from (velodyne_points/timestamps.txt).
    scans = [parse_timestamp(line) for line in
             text_lines(drive / 'velodyne_points' / 'timestamps.txt')[:10]]
    assert [stamp_ns(m) for _, m in twists] == scans


def test_cli_converts_and_reports(drive_0002, tmp_path, capsys):
    bag = tmp_path / 'cli'
    assert kitti2bag.main([str(drive_0002), '-o', str(bag), '--compress', 'jpeg',
                           '--no-progress']) == 0
    assert 'frames/s' in capsys.readouterr().out
    assert kitti2bag.main([str(drive_0002), '-o', str(bag), '--no-progress']) == 2
    assert 'exists already' in capsys.readouterr().err
