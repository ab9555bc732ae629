# SPDX-License-Identifier: Apache-2.0
"""safedrive-eval-ranging on the real KITTI object frames and on a bag with ground truth."""
import csv
import math
import re
import subprocess

import numpy as np
import pytest

from safedrive_common.bag_types import typestore
from safedrive_common.kitti import read_raw_camera_calibration
from safedrive_common.testing import venv_script
from safedrive_ranging.evaluation import PAPER_LONGITUDINAL_RMSE_M
from safedrive_ranging.priors import CLASS_PRIORS

ROW = re.compile(r'^(\S+)\s+(<10 m|10-30 m|30-50 m|all <50 m)\s+(\d+)\s+(\S+)\s+(\S+)\s+(\S+)'
                 r'\s+(\S+)')


def run_tool(*args):
    result = subprocess.run([venv_script('safedrive-eval-ranging'), *map(str, args)],
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    return result.stdout


def table(text):
    """{(class, band): (n, long RMSE, long bias, lat RMSE, lat bias)} of the printed table."""
    rows = {}
    for line in text.splitlines():
        found = ROW.match(line)
        if found:
            rows[found.group(1), found.group(2)] = (int(found.group(3)),
                                                    *map(float, found.groups()[3:]))
    return rows


@pytest.fixture(scope='module')
def kitti_objects(kitti_dir):
    return kitti_dir / 'object' / 'training'


def test_label_boxes_beat_the_paper_in_every_band(kitti_objects, tmp_path):
    text = run_tool('--kitti', kitti_objects, '--boxes', 'labels', '--out', tmp_path)
    rows = table(text)
    for (low, high), limit in PAPER_LONGITUDINAL_RMSE_M.items():
        band = '<10 m' if low == 0 else f'{low:g}-{high:g} m'
        n, lon_rmse = rows['all', band][:2]
        assert n > 0 and lon_rmse < limit, f'{band}: RMSE {lon_rmse} (limit {limit})\n{text}'
    assert rows['all', 'all <50 m'][0] == sum(
        rows['all', band][0] for band in ('<10 m', '10-30 m', '30-50 m'))
    assert (tmp_path / 'ranging_fused_labels.png').stat().st_size > 10_000
    assert 'long RMSE' in (tmp_path / 'ranging_fused_labels.txt').read_text()


def test_the_paper_method_is_worse_on_a_road_that_is_not_flat(kitti_objects):
    fused = table(run_tool('--kitti', kitti_objects, '--boxes', 'labels'))
    paper = table(run_tool('--kitti', kitti_objects, '--boxes', 'labels',
                           '--method', 'road_plane'))
    assert paper['all', '30-50 m'][1] > 2 * fused['all', '30-50 m'][1]


def test_detector_boxes_run_through_the_same_table(kitti_objects):
    text = run_tool('--kitti', kitti_objects, '--boxes', 'detector', '--per-object')
    assert re.search(r'boxes=detector \d+x\d+', text), text[:300]
    counts = re.search(r"'matched': (\d+)", text)
    assert counts and int(counts.group(1)) >= 8, text
    assert table(text)['all', 'all <50 m'][0] >= 5


def write_bag(path, camera_calibration, objects, compressed=False):
    """An MCAP bag with 2 frames: black images, KITTI camera_info, ground truth."""
    import cv2
    from rosbags.rosbag2 import StoragePlugin, Writer

    store = typestore()
    types = store.types
    Time, Header = types['builtin_interfaces/msg/Time'], types['std_msgs/msg/Header']
    Point = types['geometry_msgs/msg/Point']
    width, height = camera_calibration.width, camera_calibration.height
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        image_topic = '/camera/image_raw' + ('/compressed' if compressed else '')
        topics = {image_topic: 'sensor_msgs/msg/CompressedImage' if compressed
                  else 'sensor_msgs/msg/Image',
                  '/camera/camera_info': 'sensor_msgs/msg/CameraInfo',
                  '/ground_truth/objects': 'safedrive_msgs/msg/GroundTruthObjectArray'}
        connections = {topic: writer.add_connection(topic, kind, typestore=store)
                       for topic, kind in topics.items()}
        for frame in range(2):
            stamp_ns = 1_000_000_000 + frame * 100_000_000
            header = Header(stamp=Time(sec=stamp_ns // 10 ** 9, nanosec=stamp_ns % 10 ** 9),
                            frame_id='camera')
            black = np.zeros((height, width, 3), np.uint8)
            if compressed:
                image = types['sensor_msgs/msg/CompressedImage'](
                    header=header, format='jpeg',
                    data=np.frombuffer(cv2.imencode('.jpg', black)[1].tobytes(), np.uint8))
            else:
                image = types['sensor_msgs/msg/Image'](
                    header=header, height=height, width=width, encoding='rgb8',
                    is_bigendian=0, step=width * 3, data=black.ravel())
            roi = types['sensor_msgs/msg/RegionOfInterest'](
                x_offset=0, y_offset=0, height=0, width=0, do_rectify=False)
            info = types['sensor_msgs/msg/CameraInfo'](
                header=header, height=height, width=width, distortion_model='plumb_bob',
                d=np.zeros(5), k=camera_calibration.P_rect[:, :3].ravel(),
                r=np.eye(3).ravel(), p=camera_calibration.P_rect.ravel(), binning_x=0,
                binning_y=0, roi=roi)
            truth_objects = [types['safedrive_msgs/msg/GroundTruthObject'](
                track_id=i, class_name='Car', length_m=4.0, width_m=width_m, height_m=1.5,
                yaw_rad=0.0, center=Point(x=near_x + 2.0, y=y, z=0.0),
                nearest_face=Point(x=near_x, y=y, z=0.0), occlusion=0, truncation=0)
                for i, (near_x, y, width_m) in enumerate(objects)]
            truth = types['safedrive_msgs/msg/GroundTruthObjectArray'](
                header=header, objects=truth_objects)
            for topic, msg in ((image_topic, image), ('/camera/camera_info', info),
                               ('/ground_truth/objects', truth)):
                writer.write(connections[topic], stamp_ns,
                             store.serialize_cdr(msg, topics[topic]))


@pytest.mark.parametrize('compressed', [False, True])
def test_bag_with_ground_truth_objects(kitti_dir, tmp_path, compressed):
    calibration = read_raw_camera_calibration(
        kitti_dir / 'raw' / '2011_09_26' / 'calib_cam_to_cam.txt')
    bag = tmp_path / 'truth_bag'
    # Road-aligned cars of the typical width: the oracle boxes range back exactly.
    width = CLASS_PRIORS['Car'].width_m
    write_bag(bag, calibration, [(12.0, 0.5, width), (25.0, -4.0, width), (38.0, 6.0, width)],
              compressed)
    text = run_tool('--bag', bag, '--boxes', 'labels', '--method', 'road_plane')
    n, lon_rmse, lon_bias, lat_rmse, lat_bias = table(text)['all', 'all <50 m']
    assert n == 6, text
    assert lon_rmse < 0.02 and lat_rmse < 0.02, text


def test_tracking_labels_at_scale_on_one_held_out_sequence(kitti_dir, tmp_path):
    # 0003 (odd: not used to fit priors or sigmas), 144 frames of real labels.
    csv_path = tmp_path / 'rows.csv'
    text = run_tool('--kitti-tracking', kitti_dir / 'tracking' / 'training',
                    '--sequences', '0003', '--csv', csv_path)
    rows = list(csv.DictReader(csv_path.open()))
    labelled = [line for line in (kitti_dir / 'tracking' / 'training' / 'label_02' /
                                  '0003.txt').read_text().splitlines()
                if line.split()[2] != 'DontCare']
    assert len(rows) == len(labelled)
    assert {'sequence', 'frame', 'track_id', 'class_name', 'status', 'est_longitudinal_m',
            'longitudinal_std_m', 'lateral_std_m', 'truth_longitudinal_m'} <= set(rows[0])
    bands = {}
    for line in text.splitlines():
        fields = line.split()
        if len(fields) > 12 and fields[1] == 'm' and fields[0][0].isdigit():
            bands[fields[0]] = fields
    assert set(bands) == {'0-10', '10-20', '20-30', '30-40', '40-50'}, text
    # Recompute the 10-20 m RMSE from the CSV: the table is what the rows say.
    errors = [float(r['est_longitudinal_m']) - float(r['truth_longitudinal_m']) for r in rows
              if 10 <= float(r['truth_longitudinal_m']) < 20]
    rmse = math.sqrt(sum(e * e for e in errors) / len(errors))
    assert float(bands['10-20'][4].rstrip('!')) == pytest.approx(rmse, abs=0.01)
    assert rmse < 2.0, text
    sigmas = [float(r['longitudinal_std_m']) for r in rows if r['status'] == '0']
    assert all(s > 0 for s in sigmas)
    assert 'Per class family' in text and 'cut_off_bottom' in text
