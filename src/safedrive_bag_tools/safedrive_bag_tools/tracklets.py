# SPDX-License-Identifier: Apache-2.0
"""KITTI raw tracklet_labels.xml -> per-frame ground-truth boxes in the vehicle frame (no ROS).

The file is boost-serialization XML: tracklets/item (objectType, h, w, l, first_frame,
poses/item with tx ty tz rx ry rz state occlusion truncation ...). Poses are in the
velodyne frame with (tx, ty, tz) the centre of the box bottom and rz its yaw.
"""
from dataclasses import dataclass
import math
from pathlib import Path
import xml.etree.ElementTree as ElementTree

import numpy as np
from safedrive_bag_tools.frames import transform_points
from safedrive_common.kitti import KittiFormatError

# Tracklet class names -> KITTI class names the graph knows (Person_sitting counts as
# Pedestrian, as in safedrive_common.kitti).
CLASS_NAMES = {'Person (sitting)': 'Pedestrian', 'Person_sitting': 'Pedestrian',
               'Person': 'Pedestrian'}
OCCLUSION_UNKNOWN = 3   # GroundTruthObject: KITTI 0..2, 3 unknown (tracklet -1)
TRUNCATION_UNSET = 255  # tracklet -1 (unset); 0 in image, 1 truncated, 2 out, 99 behind


@dataclass
class TrackletPose:
    frame: int
    translation: tuple  # (tx, ty, tz) velodyne frame, box bottom centre
    yaw_rad: float      # rz
    occlusion: int
    truncation: int


@dataclass
class Tracklet:
    track_id: int       # index in the file
    class_name: str
    height_m: float
    width_m: float
    length_m: float
    poses: list


@dataclass
class GroundTruthBox:
    """One labelled object in one frame, vehicle frame (REP 103)."""

    track_id: int
    class_name: str
    length_m: float
    width_m: float
    height_m: float
    yaw_rad: float
    center: tuple        # (x, y, z) box bottom centre
    nearest_face: tuple  # (x, y, z) bottom centre of the vertical face nearest the origin
    occlusion: int
    truncation: int


def _text(element, tag, path, where):
    child = element.find(tag)
    if child is None or child.text is None:
        raise KittiFormatError(f'{path}: {where} has no <{tag}>')
    return child.text.strip()


def _number(element, tag, path, where, kind=float):
    text = _text(element, tag, path, where)
    try:
        return kind(float(text)) if kind is int else kind(text)
    except ValueError:
        raise KittiFormatError(f'{path}: {where} <{tag}> is {text!r}, not a number') from None


def _items(parent, path, where):
    """The <item> children of a boost-serialized list, checked against its <count>."""
    items = parent.findall('item')
    count = _number(parent, 'count', path, where, int)
    if count != len(items):
        raise KittiFormatError(
            f'{path}: {where} says count {count} but holds {len(items)} items (truncated?)')
    return items


def read_tracklets(path):
    path = Path(path)
    if not path.is_file():
        raise KittiFormatError(f'{path}: tracklet file not found')
    try:
        root = ElementTree.parse(path).getroot()
    except ElementTree.ParseError as error:
        raise KittiFormatError(f'{path}: broken XML: {error}') from None
    tracklets_element = root.find('tracklets')
    if tracklets_element is None:
        raise KittiFormatError(f'{path}: no <tracklets> element (not a KITTI tracklet file)')
    tracklets = []
    for index, item in enumerate(_items(tracklets_element, path, '<tracklets>')):
        where = f'tracklet {index}'
        poses_element = item.find('poses')
        if poses_element is None:
            raise KittiFormatError(f'{path}: {where} has no <poses>')
        first_frame = _number(item, 'first_frame', path, where, int)
        poses = []
        for offset, pose in enumerate(_items(poses_element, path, f'{where} <poses>')):
            pose_where = f'{where} pose {offset}'
            poses.append(TrackletPose(
                frame=first_frame + offset,
                translation=tuple(_number(pose, t, path, pose_where) for t in ('tx', 'ty', 'tz')),
                yaw_rad=_number(pose, 'rz', path, pose_where),
                occlusion=_number(pose, 'occlusion', path, pose_where, int),
                truncation=_number(pose, 'truncation', path, pose_where, int)))
        object_type = _text(item, 'objectType', path, where)
        tracklets.append(Tracklet(
            track_id=index, class_name=CLASS_NAMES.get(object_type, object_type),
            height_m=_number(item, 'h', path, where), width_m=_number(item, 'w', path, where),
            length_m=_number(item, 'l', path, where), poses=poses))
    return tracklets


def nearest_face_center(center_xy, yaw_rad, length_m, width_m):
    """Centre (x, y) of the box's vertical face nearest the origin (the bumper)."""
    heading = np.array([math.cos(yaw_rad), math.sin(yaw_rad)])
    normal = np.array([-heading[1], heading[0]])
    center_xy = np.asarray(center_xy, dtype=float)
    faces = [center_xy + sign * half * axis
             for axis, half in ((heading, length_m / 2), (normal, width_m / 2))
             for sign in (1.0, -1.0)]
    return min(faces, key=lambda face: float(np.hypot(*face)))


def boxes_by_frame(tracklets, velo_to_vehicle):
    """{frame: [GroundTruthBox, ...]} with every pose moved into the vehicle frame."""
    rotation = velo_to_vehicle[:3, :3]
    frames = {}
    for tracklet in tracklets:
        for pose in tracklet.poses:
            center = transform_points(velo_to_vehicle, [pose.translation])[0]
            direction = rotation @ [math.cos(pose.yaw_rad), math.sin(pose.yaw_rad), 0.0]
            yaw = math.atan2(direction[1], direction[0])
            face_xy = nearest_face_center(center[:2], yaw, tracklet.length_m, tracklet.width_m)
            frames.setdefault(pose.frame, []).append(GroundTruthBox(
                track_id=tracklet.track_id, class_name=tracklet.class_name,
                length_m=tracklet.length_m, width_m=tracklet.width_m,
                height_m=tracklet.height_m, yaw_rad=yaw, center=tuple(center),
                nearest_face=(float(face_xy[0]), float(face_xy[1]), float(center[2])),
                occlusion=pose.occlusion if 0 <= pose.occlusion <= 2 else OCCLUSION_UNKNOWN,
                truncation=pose.truncation if 0 <= pose.truncation <= 254 else TRUNCATION_UNSET))
    return frames
