# SPDX-License-Identifier: Apache-2.0
"""Build rosbags message objects (and their CDR bytes) for the converter; no rclpy.

All types come from safedrive_common.bag_types.typestore(): Jazzy plus safedrive_msgs
registered from the same .msg files the live graph uses.
"""
import cv2
import numpy as np
from safedrive_bag_tools.frames import rotation_to_quaternion
from safedrive_common.bag_types import typestore

IMAGE = 'sensor_msgs/msg/Image'
COMPRESSED_IMAGE = 'sensor_msgs/msg/CompressedImage'
CAMERA_INFO = 'sensor_msgs/msg/CameraInfo'
TWIST = 'geometry_msgs/msg/TwistStamped'
NAV_SAT_FIX = 'sensor_msgs/msg/NavSatFix'
POINT_CLOUD = 'sensor_msgs/msg/PointCloud2'
GROUND_TRUTH = 'safedrive_msgs/msg/GroundTruthObjectArray'
TF_MESSAGE = 'tf2_msgs/msg/TFMessage'

# The plain values: Foxglove reads only these (not compressed_image_transport's verbose
# 'rgb8; jpeg compressed bgr8'), and image_transport decodes them as bgr8 JPEG/PNG.
COMPRESSED_FORMATS = {'jpeg': 'jpeg', 'png': 'png'}


def _type(name):
    return typestore().types[name]


def serialize(msg):
    """CDR bytes, zero-padded to a multiple of 4 as rmw_fastrtps sends them.

    So a bag holds exactly the bytes a live publisher puts on the wire, and what the
    recorder stores after a replay is byte-identical to what was played.
    """
    data = bytes(typestore().serialize_cdr(msg, msg.__msgtype__))
    return data + bytes(-len(data) % 4)


def deserialize(data, msgtype):
    return typestore().deserialize_cdr(data, msgtype)


def header(stamp_ns, frame_id):
    sec, nanosec = divmod(int(stamp_ns), 1_000_000_000)
    return _type('std_msgs/msg/Header')(
        stamp=_type('builtin_interfaces/msg/Time')(sec=sec, nanosec=nanosec),
        frame_id=frame_id)


def image(rgb, stamp_ns, frame_id):
    height, width = rgb.shape[:2]
    return _type(IMAGE)(
        header=header(stamp_ns, frame_id), height=height, width=width, encoding='rgb8',
        is_bigendian=0, step=width * 3, data=np.ascontiguousarray(rgb).reshape(-1))


def compressed_image(data, fmt, stamp_ns, frame_id):
    return _type(COMPRESSED_IMAGE)(
        header=header(stamp_ns, frame_id), format=COMPRESSED_FORMATS[fmt],
        data=np.frombuffer(data, dtype=np.uint8))


def encode_image(rgb, fmt, jpeg_quality=90):
    """RGB array -> JPEG or PNG bytes (OpenCV wants BGR)."""
    bgr = cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR)
    params = [cv2.IMWRITE_JPEG_QUALITY, int(jpeg_quality)] if fmt == 'jpeg' else []
    ok, encoded = cv2.imencode('.jpg' if fmt == 'jpeg' else '.png', bgr, params)
    if not ok:
        raise ValueError(f'OpenCV could not encode a {fmt} image')
    return encoded.tobytes()


def decode_compressed_to_image(data):
    """CDR of a CompressedImage -> CDR of the rgb8 Image a camera driver would publish."""
    msg = deserialize(data, COMPRESSED_IMAGE)
    bgr = cv2.imdecode(np.asarray(msg.data, dtype=np.uint8), cv2.IMREAD_COLOR)
    if bgr is None:
        raise ValueError(f'cannot decode CompressedImage of format {msg.format!r}')
    rgb = cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
    out = _type(IMAGE)(header=msg.header, height=rgb.shape[0], width=rgb.shape[1],
                       encoding='rgb8', is_bigendian=0, step=rgb.shape[1] * 3,
                       data=rgb.reshape(-1))
    return serialize(out)


def monocular_projection(P_rect):
    """P of one rectified camera as ROS states it: [K | 0] (Tx = Ty = 0).

    KITTI's P_rect_02 carries camera 2's offset from camera 0 in its 4th column; for a
    monocular consumer (image_geometry) that column means a stereo baseline. The offset
    goes into TF instead (frames.static_transforms).
    """
    P = np.zeros((3, 4))
    P[:, :3] = np.asarray(P_rect, dtype=float)[:, :3]
    return P


def camera_info(calibration, stamp_ns, frame_id):
    """Rectified monocular camera: K = P[:, :3], zero distortion, R = I, P = [K | 0]."""
    P = monocular_projection(calibration.P_rect)
    return _type(CAMERA_INFO)(
        header=header(stamp_ns, frame_id), height=calibration.height,
        width=calibration.width, distortion_model='plumb_bob', d=np.zeros(5),
        k=P[:, :3].reshape(-1), r=np.eye(3).reshape(-1), p=P.reshape(-1),
        binning_x=0, binning_y=0,
        roi=_type('sensor_msgs/msg/RegionOfInterest')(
            x_offset=0, y_offset=0, height=0, width=0, do_rectify=False))


def twist(stamp_ns, frame_id, linear, angular):
    vector = _type('geometry_msgs/msg/Vector3')
    return _type(TWIST)(
        header=header(stamp_ns, frame_id),
        twist=_type('geometry_msgs/msg/Twist')(
            linear=vector(*(float(v) for v in linear)),
            angular=vector(*(float(v) for v in angular))))


def oxts_twist(oxts, stamp_ns, frame_id):
    """Forward, left, up speed and the rates about those axes (wu: yaw rate)."""
    return twist(stamp_ns, frame_id, (oxts['vf'], oxts['vl'], oxts['vu']),
                 (oxts['wf'], oxts['wl'], oxts['wu']))


def nav_sat_fix(oxts, stamp_ns, frame_id):
    status_type = _type('sensor_msgs/msg/NavSatStatus')
    fix = _type(NAV_SAT_FIX)
    has_fix = oxts['numsats'] > 0 and oxts['posmode'] > 0
    # pos_accuracy is the north/east accuracy; the vertical is approximated by it too.
    variance = oxts['pos_accuracy'] ** 2
    return fix(
        header=header(stamp_ns, frame_id),
        status=status_type(
            status=status_type.STATUS_FIX if has_fix else status_type.STATUS_NO_FIX,
            service=status_type.SERVICE_GPS),
        latitude=oxts['lat'], longitude=oxts['lon'], altitude=oxts['alt'],
        position_covariance=np.diag([variance, variance, variance]).reshape(-1),
        position_covariance_type=fix.COVARIANCE_TYPE_APPROXIMATED)


def point_cloud(scan, stamp_ns, frame_id):
    """(N, 4) float32 x, y, z, reflectance -> PointCloud2 with fields x y z intensity."""
    field = _type('sensor_msgs/msg/PointField')
    fields = [field(name=name, offset=4 * i, datatype=field.FLOAT32, count=1)
              for i, name in enumerate(('x', 'y', 'z', 'intensity'))]
    scan = np.ascontiguousarray(scan, dtype='<f4')
    return _type(POINT_CLOUD)(
        header=header(stamp_ns, frame_id), height=1, width=len(scan), fields=fields,
        is_bigendian=False, point_step=16, row_step=16 * len(scan),
        data=scan.view(np.uint8).reshape(-1), is_dense=True)


def ground_truth(boxes, stamp_ns, frame_id):
    point = _type('geometry_msgs/msg/Point')
    item = _type('safedrive_msgs/msg/GroundTruthObject')
    objects = [item(track_id=box.track_id, class_name=box.class_name,
                    length_m=box.length_m, width_m=box.width_m, height_m=box.height_m,
                    yaw_rad=box.yaw_rad, center=point(*(float(v) for v in box.center)),
                    nearest_face=point(*(float(v) for v in box.nearest_face)),
                    occlusion=box.occlusion, truncation=box.truncation)
               for box in boxes]
    return _type(GROUND_TRUTH)(header=header(stamp_ns, frame_id), objects=objects)


def tf_message(edges, stamp_ns):
    """[(parent, child, 4x4)] -> tf2_msgs/TFMessage of TransformStamped (parent <- child)."""
    vector, quaternion = _type('geometry_msgs/msg/Vector3'), _type('geometry_msgs/msg/Quaternion')
    transforms = []
    for parent, child, matrix in edges:
        q = rotation_to_quaternion(matrix[:3, :3])
        transforms.append(_type('geometry_msgs/msg/TransformStamped')(
            header=header(stamp_ns, parent), child_frame_id=child,
            transform=_type('geometry_msgs/msg/Transform')(
                translation=vector(*(float(v) for v in matrix[:3, 3])),
                rotation=quaternion(*(float(v) for v in q)))))
    return _type(TF_MESSAGE)(transforms=transforms)
