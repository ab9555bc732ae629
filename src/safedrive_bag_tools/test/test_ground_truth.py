# SPDX-License-Identifier: Apache-2.0
"""Tracklets (real boost-serialization format) -> ground truth in the vehicle frame."""
import math

import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from safedrive_bag_tools.frames import read_velo_to_cam, velodyne_to_vehicle
from safedrive_bag_tools.kitti2bag import ConversionOptions, convert_drive
from safedrive_bag_tools.tracklets import boxes_by_frame, read_tracklets
from safedrive_common.bag_types import typestore
from safedrive_common.kitti import KittiFormatError, read_raw_camera_calibration

POSE = """\
\t\t\t<item>
\t\t\t\t<tx>{tx}</tx>
\t\t\t\t<ty>{ty}</ty>
\t\t\t\t<tz>{tz}</tz>
\t\t\t\t<rx>0.000000</rx>
\t\t\t\t<ry>0.000000</ry>
\t\t\t\t<rz>{rz}</rz>
\t\t\t\t<state>1</state>
\t\t\t\t<occlusion>{occlusion}</occlusion>
\t\t\t\t<occlusion_kf>1</occlusion_kf>
\t\t\t\t<truncation>{truncation}</truncation>
\t\t\t\t<amt_occlusion>0.0</amt_occlusion>
\t\t\t\t<amt_occlusion_kf>-1</amt_occlusion_kf>
\t\t\t\t<amt_border_l>0.0</amt_border_l>
\t\t\t\t<amt_border_r>0.0</amt_border_r>
\t\t\t\t<amt_border_kf>-1</amt_border_kf>
\t\t\t</item>
"""

TRACKLET = """\
\t<item class_id="1" tracking_level="0" version="1">
\t\t<objectType>{kind}</objectType>
\t\t<h>{h}</h>
\t\t<w>{w}</w>
\t\t<l>{l}</l>
\t\t<first_frame>{first}</first_frame>
\t\t<poses class_id="2" tracking_level="0" version="0">
\t\t\t<count>{count}</count>
\t\t\t<item_version>2</item_version>
{poses}\t\t</poses>
\t\t<finished>1</finished>
\t</item>
"""

HEAD = """\
<?xml version="1.0" encoding="UTF-8" standalone="yes" ?>
<!DOCTYPE boost_serialization>
<boost_serialization signature="serialization::archive" version="9">
<tracklets class_id="0" tracking_level="0" version="0">
\t<count>{count}</count>
\t<item_version>1</item_version>
"""
TAIL = '</tracklets>\n</boost_serialization>\n'


def tracklet_xml(tracklets):
    """tracklets: [(kind, (h, w, l), first_frame, [(tx, ty, tz, rz, occ, trunc), ...])]."""
    items = []
    for kind, (h, w, l), first, poses in tracklets:
        text = ''.join(POSE.format(tx=p[0], ty=p[1], tz=p[2], rz=p[3], occlusion=p[4],
                                   truncation=p[5]) for p in poses)
        items.append(TRACKLET.format(kind=kind, h=h, w=w, l=l, first=first, count=len(poses),
                                     poses=text))
    return HEAD.format(count=len(tracklets)) + ''.join(items) + TAIL


# A car 10 m ahead of the velodyne on the road (velodyne 1.73 m up), heading like ego,
# for frames 2-4; a sitting person to the front left, turned 90 degrees, frames 0-1.
CAR = ('Car', (1.5, 1.8, 4.0), 2, [(10.0, 0.0, -1.73, 0.0, 0, 0)] * 3)
PERSON = ('Person (sitting)', (1.2, 0.6, 0.8), 0,
          [(4.0, 6.0, -1.73, math.pi / 2, -1, -1), (4.0, 6.0, -1.73, math.pi / 2, 1, 1)])


@pytest.fixture
def calibration(drive_0002):
    day = drive_0002.parent
    return (read_raw_camera_calibration(day / 'calib_cam_to_cam.txt'),
            read_velo_to_cam(day / 'calib_velo_to_cam.txt'))


def test_reader_parses_the_boost_format(tmp_path):
    path = tmp_path / 'tracklet_labels.xml'
    path.write_text(tracklet_xml([CAR, PERSON]))
    car, person = read_tracklets(path)
    assert (car.class_name, car.height_m, car.width_m, car.length_m) == ('Car', 1.5, 1.8, 4.0)
    assert [p.frame for p in car.poses] == [2, 3, 4]
    assert person.class_name == 'Pedestrian' and person.track_id == 1
    assert person.poses[0].translation == (4.0, 6.0, -1.73)


def test_box_lands_where_the_camera_sees_it(calibration, tmp_path):
    """Checked against the projection formula of the shared README, P @ R_rect @ Tr @ X."""
    camera, velo_to_cam = calibration
    path = tmp_path / 'tracklet_labels.xml'
    path.write_text(tracklet_xml([CAR, PERSON]))
    boxes = boxes_by_frame(read_tracklets(path), velodyne_to_vehicle(velo_to_cam, camera))
    car = boxes[2][0]
    point = np.array([10.0, 0.0, -1.73, 1.0])
    projected = camera.P_rect @ np.vstack([camera.R_rect @ velo_to_cam[:3], [0, 0, 0, 1]]) \
        @ point
    # Camera 2 coordinates: undo K (P = K [I | t]); the vehicle frame hangs off camera 2,
    # 1.65 m up and 1.65 m behind the bumper, axes x = z_cam, y = -x_cam, z = -y_cam.
    x_cam, y_cam, z_cam = np.linalg.solve(camera.P_rect[:, :3], projected)
    expected = (z_cam - 1.65, -x_cam, 1.65 - y_cam)
    assert np.allclose(car.center, expected, atol=1e-9)
    # README facts: velodyne 0.27 m behind the camera and 1.73 m up; the road is at z ~ 0.
    assert car.center[0] == pytest.approx(10.0 - 0.27 - 1.65, abs=0.05)
    assert car.center[1] == pytest.approx(0.0, abs=0.1)
    assert car.center[2] == pytest.approx(0.0, abs=0.2)
    assert car.yaw_rad == pytest.approx(0.0, abs=0.02)
    # Seen from behind: the nearest face is the rear, half a length nearer.
    assert car.nearest_face[0] == pytest.approx(car.center[0] - 2.0, abs=0.01)
    assert car.nearest_face[1] == pytest.approx(car.center[1], abs=0.05)
    person = boxes[0][0]
    assert person.yaw_rad == pytest.approx(math.pi / 2, abs=0.02)
    assert person.center[1] == pytest.approx(6.0, abs=0.1)   # left is +y
    # Turned 90 degrees: its length lies along y; the face nearest ego is the right side.
    assert person.nearest_face[1] == pytest.approx(person.center[1] - 0.4, abs=0.02)
    assert (person.occlusion, person.truncation) == (3, 255)   # -1: unset in the file


def test_converter_writes_one_array_per_frame(drive_copy, tmp_path, calibration):
    drive = drive_copy()
    (drive / 'tracklet_labels.xml').write_text(tracklet_xml([CAR, PERSON]))
    bag = tmp_path / 'gt'
    convert_drive(drive, bag, ConversionOptions(compress='jpeg', progress=False))
    with AnyReader([bag], default_typestore=typestore()) as reader:
        connections = [c for c in reader.connections if c.topic == '/ground_truth/objects']
        arrays = [reader.deserialize(d, c.msgtype) for c, _, d in reader.messages(connections)]
        images = [reader.deserialize(d, c.msgtype).header.stamp for c, _, d in
                  reader.messages([c for c in reader.connections
                                   if c.topic == '/camera/image_raw/compressed'])]
    assert len(arrays) == 10
    assert [a.header.stamp for a in arrays] == images
    assert all(a.header.frame_id == 'base_link' for a in arrays)
    content = [[(o.track_id, o.class_name) for o in a.objects] for a in arrays]
    assert content == [[(1, 'Pedestrian')]] * 2 + [[(0, 'Car')]] * 3 + [[]] * 5
    car = arrays[3].objects[0]
    assert (car.length_m, car.width_m, car.height_m) == (4.0, 1.8, 1.5)
    assert car.center.x == pytest.approx(8.08, abs=0.05)
    assert car.nearest_face.x == pytest.approx(car.center.x - 2.0, abs=0.01)


@pytest.mark.parametrize('damage, message', [
    (lambda text: text[:len(text) // 2], 'broken XML'),
    (lambda text: text.replace('<count>3</count>', '<count>4</count>'), 'count 4'),
    (lambda text: text.replace('<tx>10.0</tx>', '<tx>ten</tx>'), "'ten', not a number"),
    (lambda text: text.replace('<tracklets', '<tracks').replace('</tracklets', '</tracks'),
     'no <tracklets>'),
])
def test_bad_tracklet_files_name_the_file(tmp_path, damage, message):
    path = tmp_path / 'tracklet_labels.xml'
    path.write_text(damage(tracklet_xml([CAR])))
    with pytest.raises(KittiFormatError) as error:
        read_tracklets(path)
    assert str(path) in str(error.value) and message in str(error.value)
