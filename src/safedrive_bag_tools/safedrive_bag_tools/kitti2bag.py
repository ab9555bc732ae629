# SPDX-License-Identifier: Apache-2.0
"""safedrive-kitti2bag: one KITTI raw synced drive -> a rosbag2 MCAP bag.

Everything that is not measured by the drive's own files is said so, in a warning and in
the bag's custom_data (safedrive.* keys): nominal stamps, lidar-derived or constant ego
speed. See README.md of this package for topics and fallbacks.
"""
import argparse
from dataclasses import dataclass, field
import logging
import sys
import time

from safedrive_bag_tools import kitti_raw, messages
from safedrive_bag_tools.bagio import AtomicBagWriter, BagExistsError
from safedrive_bag_tools.frames import (CAMERA_FRAME, CameraMount, GPS_FRAME,
                                        read_rigid_calibration, read_velo_to_cam,
                                        static_transforms, VEHICLE_FRAME, VELODYNE_FRAME,
                                        velodyne_to_vehicle)
from safedrive_bag_tools.lidar_odometry import LidarOdometry
from safedrive_bag_tools.tracklets import boxes_by_frame, read_tracklets
from safedrive_common.kitti import KittiFormatError, read_raw_camera_calibration
from tqdm import tqdm

LOG = logging.getLogger('safedrive.kitti2bag')

TOPIC_IMAGE = '/camera/image_raw'
TOPIC_COMPRESSED = '/camera/image_raw/compressed'
TOPIC_CAMERA_INFO = '/camera/camera_info'
TOPIC_TWIST = '/vehicle/twist'
TOPIC_FIX = '/vehicle/fix'
TOPIC_POINTS = '/velodyne/points'
TOPIC_GROUND_TRUTH = '/ground_truth/objects'
TOPIC_TF_STATIC = '/tf_static'

ATTRIBUTION = ('KITTI raw data, Geiger, Lenz, Stiller, Urtasun, "Vision meets Robotics: '
               'The KITTI Dataset", IJRR 2013; CC BY-NC-SA 3.0')


@dataclass
class ConversionOptions:
    compress: str = None            # None (raw rgb8), 'jpeg' or 'png'
    jpeg_quality: int = 90
    lidar: bool = False             # also write the velodyne scans as PointCloud2
    ego_speed_from: str = None      # 'oxts' or 'lidar'; None: oxts when the drive has it
    ego_speed_mps: float = None     # constant ego speed (overrides ego_speed_from)
    mount: CameraMount = field(default_factory=CameraMount)
    overwrite: bool = False
    progress: bool = True
    skip_missing_images: bool = False   # convert around missing PNGs (logged, in metadata)


@dataclass
class ConversionReport:
    bag_dir: str
    frames: int
    seconds: float
    counts: dict
    custom_data: dict

    @property
    def frames_per_second(self):
        return self.frames / self.seconds if self.seconds > 0 else float('inf')


def _camera_stamps(layout):
    if layout.image_timestamps is not None:
        stamps = kitti_raw.read_timestamps(layout.image_timestamps, layout.frames)
        return stamps, 'image_02/timestamps.txt'
    start = kitti_raw.nominal_start_ns(layout.drive_dir)
    LOG.warning('%s: no image_02/timestamps.txt; using nominal stamps, one frame every '
                '%.4f s from the drive date at 00:00 UTC', layout.drive_dir,
                kitti_raw.NOMINAL_PERIOD_S)
    return (kitti_raw.nominal_stamps(layout.frames, start),
            f'nominal: frame * {kitti_raw.NOMINAL_PERIOD_S} s from the drive date 00:00 UTC '
            '(the drive has no image_02/timestamps.txt)')


def _check_missing_images(layout, options):
    """A gap in the images is an error, unless the user opted in to skipping them."""
    missing = list(layout.missing_frames)
    if not missing:
        return
    files = ', '.join(str(layout.image_path(f)) for f in missing[:3])
    more = f' and {len(missing) - 3} more' if len(missing) > 3 else ''
    if not options.skip_missing_images:
        raise KittiFormatError(
            f'{files}{more}: image not found ({len(missing)} of frames 0-'
            f'{max(max(layout.frames), missing[-1])} missing; a synced drive has one PNG '
            'per frame). Pass --skip-missing-images to convert without those frames')
    LOG.warning('%s%s: image not found; %d frame(s) skipped (--skip-missing-images): the '
                'bag has a gap there', files, more, len(missing))


def _ego_speed_source(layout, options):
    """'oxts', 'lidar', 'constant' or 'none', checked against the files the drive has."""
    if options.ego_speed_mps is not None:
        return 'constant'
    wanted = options.ego_speed_from or ('oxts' if layout.oxts_dir else None)
    if wanted == 'oxts' and layout.oxts_dir is None:
        raise KittiFormatError(f'{layout.drive_dir / "oxts" / "data"}: not found; ego speed '
                               'from oxts needs it (use --ego-speed-from lidar or --ego-speed)')
    if wanted == 'lidar' and layout.velodyne_dir is None:
        raise KittiFormatError(f'{layout.drive_dir / "velodyne_points" / "data"}: not found; '
                               '--ego-speed-from lidar needs the velodyne scans')
    if wanted is None:
        LOG.warning('%s: no oxts; /vehicle/twist is NOT written. Pick a source: '
                    '--ego-speed-from lidar or --ego-speed M_PER_S', layout.drive_dir)
        return 'none'
    return wanted


def _describe_ego_source(source, options):
    return {'oxts': 'oxts: vf vl vu wf wl wu of the GPS/IMU of the drive',
            'lidar': 'lidar: velodyne scan-to-scan ICP (derived, not measured)',
            'constant': f'constant: {options.ego_speed_mps} m/s given by the user (not measured)',
            'none': 'none: no /vehicle/twist in this bag'}[source]


class _DriveConverter:
    """One conversion: reads the drive frame by frame and writes every topic."""

    def __init__(self, layout, options, bag):
        self.layout, self.options, self.bag = layout, options, bag
        self.calibration = read_raw_camera_calibration(layout.calib_cam_to_cam)
        self.camera_stamps, self.stamps_source = _camera_stamps(layout)
        self.ego_source = _ego_speed_source(layout, options)
        self.oxts_stamps = self._oxts_stamps() if layout.oxts_dir else None
        self.velodyne_stamps = (
            kitti_raw.read_timestamps(layout.velodyne_timestamps, layout.frames)
            if layout.velodyne_timestamps else self.camera_stamps)
        self.needs_scans = options.lidar or self.ego_source == 'lidar'
        if self.needs_scans and layout.velodyne_dir is None:
            raise KittiFormatError(
                f'{layout.drive_dir / "velodyne_points" / "data"}: not found (--lidar)')
        self.boxes = self._ground_truth()
        self.transforms, self.tf_source = self._static_transforms()
        self.odometry = LidarOdometry() if self.ego_source == 'lidar' else None

    def _oxts_stamps(self):
        path = self.layout.oxts_dir / 'timestamps.txt'
        if path.is_file():
            return kitti_raw.read_timestamps(path, self.layout.frames)
        LOG.warning('%s: not found; oxts messages get the camera stamps', path)
        return self.camera_stamps

    def _ground_truth(self):
        if self.layout.tracklets is None:
            return None
        tracklets = read_tracklets(self.layout.tracklets)
        transform = velodyne_to_vehicle(read_velo_to_cam(self.layout.calib_velo_to_cam),
                                        self.calibration, self.options.mount)
        LOG.info('%s: %d tracklets -> %s', self.layout.tracklets, len(tracklets),
                 TOPIC_GROUND_TRUTH)
        return boxes_by_frame(tracklets, transform)

    def _static_transforms(self):
        """TF edges of the drive; the velodyne and IMU parts only where calibrated."""
        layout, parts = self.layout, ['base_link -> camera_optical_frame: camera mount']
        velo = imu = None
        if layout.calib_velo_to_cam.is_file():
            velo = read_velo_to_cam(layout.calib_velo_to_cam)
            parts.append('-> velodyne: calib_velo_to_cam, R_rect_00, P_rect_02 offset')
            if layout.calib_imu_to_velo.is_file():
                imu = read_rigid_calibration(layout.calib_imu_to_velo)
                parts.append('-> imu -> gps: calib_imu_to_velo, identity')
            else:
                LOG.warning('%s: not found; /tf_static has no imu frame',
                            layout.calib_imu_to_velo)
        else:
            LOG.warning('%s: not found; /tf_static has no velodyne or imu frame',
                        layout.calib_velo_to_cam)
        return (static_transforms(self.calibration, velo, imu, self.options.mount),
                ' '.join(parts))

    def custom_data(self):
        options = self.options
        encoding = {None: 'rgb8 sensor_msgs/Image', 'png': 'png (the original files)',
                    'jpeg': f'jpeg quality {options.jpeg_quality}'}[options.compress]
        return {
            'safedrive.source': self.layout.drive_dir.name,
            'safedrive.attribution': ATTRIBUTION,
            'safedrive.frames': str(len(self.layout.frames)),
            'safedrive.stamps': self.stamps_source,
            'safedrive.ego_speed_source': _describe_ego_source(self.ego_source, options),
            'safedrive.image_encoding': encoding,
            'safedrive.ground_truth': 'tracklet_labels.xml' if self.boxes is not None
            else 'none (the drive has no tracklet_labels.xml)',
            'safedrive.camera_height_m': str(options.mount.height_m),
            'safedrive.camera_to_bumper_m': str(options.mount.to_bumper_m),
            'safedrive.vehicle_frame': f'{VEHICLE_FRAME}: REP 103, origin on the road below '
                                       'the middle of the front bumper',
            'safedrive.tf_static': self.tf_source,
            'safedrive.camera_info': 'monocular: P = [K | 0], R = I (camera 2 offset in TF)',
            'safedrive.missing_images': (
                'skipped frames ' + ' '.join(str(f) for f in self.layout.missing_frames)
                + ' (image_02/data has no PNG for them; the bag has no message there)')
            if self.layout.missing_frames else 'none',
        }

    def convert_frame(self, index, frame):
        layout, options, calibration = self.layout, self.options, self.calibration
        stamp = self.camera_stamps[index]
        if index == 0:
            self._write(TOPIC_TF_STATIC, messages.tf_message(self.transforms, stamp), stamp)
        png, rgb = kitti_raw.read_png_rgb(layout.image_path(frame), calibration.width,
                                          calibration.height)
        if options.compress is None:
            self._write(TOPIC_IMAGE, messages.image(rgb, stamp, CAMERA_FRAME), stamp)
        else:
            data = png if options.compress == 'png' else messages.encode_image(
                rgb, 'jpeg', options.jpeg_quality)
            self._write(TOPIC_COMPRESSED, messages.compressed_image(
                data, options.compress, stamp, CAMERA_FRAME), stamp)
        self._write(TOPIC_CAMERA_INFO, messages.camera_info(calibration, stamp, CAMERA_FRAME),
                    stamp)
        if self.oxts_stamps is not None:
            oxts = kitti_raw.read_oxts(layout.oxts_path(frame))
            oxts_stamp = self.oxts_stamps[index]
            if self.ego_source == 'oxts':
                self._write(TOPIC_TWIST, messages.oxts_twist(oxts, oxts_stamp, VEHICLE_FRAME),
                            oxts_stamp)
            self._write(TOPIC_FIX, messages.nav_sat_fix(oxts, oxts_stamp, GPS_FRAME),
                        oxts_stamp)
        if self.ego_source == 'constant':
            self._write(TOPIC_TWIST, messages.twist(
                stamp, VEHICLE_FRAME, (options.ego_speed_mps, 0, 0), (0, 0, 0)), stamp)
        if self.needs_scans:
            self._convert_scan(index, frame)
        if self.boxes is not None:
            self._write(TOPIC_GROUND_TRUTH, messages.ground_truth(
                self.boxes.get(frame, []), stamp, VEHICLE_FRAME), stamp)

    def _convert_scan(self, index, frame):
        scan = kitti_raw.read_velodyne(self.layout.velodyne_path(frame))
        stamp = self.velodyne_stamps[index]
        if self.options.lidar:
            self._write(TOPIC_POINTS, messages.point_cloud(scan, stamp, VELODYNE_FRAME), stamp)
        if self.odometry is None:
            return
        motion = self.odometry.add_scan(scan, stamp * 1e-9)
        if motion is None:
            return
        linear = motion.velocity_mps
        angular = (0.0, 0.0, motion.yaw_rate_rps)
        if index == 1:
            # The first scan has no predecessor: it gets the speed over the first interval.
            first = self.velodyne_stamps[0]
            self._write(TOPIC_TWIST, messages.twist(first, VEHICLE_FRAME, linear, angular),
                        first)
        self._write(TOPIC_TWIST, messages.twist(stamp, VEHICLE_FRAME, linear, angular), stamp)

    def _write(self, topic, msg, stamp):
        self.bag.write(topic, msg.__msgtype__, stamp, messages.serialize(msg))


def convert_drive(drive_dir, bag_dir, options=None):
    """Convert a drive; returns a ConversionReport. Raises KittiFormatError on bad input."""
    options = options or ConversionOptions()
    if options.compress not in (None, 'jpeg', 'png'):
        raise ValueError(f'compress must be jpeg or png, not {options.compress!r}')
    layout = kitti_raw.find_drive(drive_dir)
    _check_missing_images(layout, options)
    started = time.perf_counter()
    with AtomicBagWriter(bag_dir, overwrite=options.overwrite) as bag:
        converter = _DriveConverter(layout, options, bag)
        custom = converter.custom_data()
        for key, value in custom.items():
            bag.set_custom_data(key, value)
        LOG.info('%s: stamps %s; ego speed %s', layout.drive_dir.name,
                 custom['safedrive.stamps'], custom['safedrive.ego_speed_source'])
        frames = tqdm(list(enumerate(layout.frames)), desc='kitti2bag', unit='frame',
                      disable=not options.progress, file=sys.stderr)
        for index, frame in frames:
            converter.convert_frame(index, frame)
    seconds = time.perf_counter() - started
    return ConversionReport(bag_dir=str(bag_dir), frames=len(layout.frames), seconds=seconds,
                            counts=dict(bag.counts), custom_data=custom)


def build_parser():
    parser = argparse.ArgumentParser(
        prog='safedrive-kitti2bag',
        description='Convert a KITTI raw synced+rectified drive to a rosbag2 MCAP bag '
                    '(camera image_02, camera_info, oxts twist/fix, tracklets, velodyne).')
    parser.add_argument('drive_dir', help='…/2011_09_26/2011_09_26_drive_XXXX_sync (the day '
                        'folder above it holds the calib_*.txt files)')
    parser.add_argument('-o', '--output', required=True, help='bag folder to create')
    parser.add_argument('--compress', choices=('jpeg', 'png'),
                        help='write sensor_msgs/CompressedImage on %s instead of raw rgb8 '
                        'on %s' % (TOPIC_COMPRESSED, TOPIC_IMAGE))
    parser.add_argument('--jpeg-quality', type=int, default=90, help='1-100 (default 90)')
    parser.add_argument('--lidar', action='store_true',
                        help=f'also write velodyne scans as PointCloud2 on {TOPIC_POINTS}')
    speed = parser.add_mutually_exclusive_group()
    speed.add_argument('--ego-speed-from', choices=('oxts', 'lidar'),
                       help='source of /vehicle/twist (default: oxts when the drive has it)')
    speed.add_argument('--ego-speed', type=float, metavar='M_PER_S',
                       help='constant forward ego speed for drives without oxts')
    parser.add_argument('--camera-to-bumper', type=float, default=CameraMount().to_bumper_m,
                        metavar='M', help='camera to front bumper distance for the vehicle '
                        'frame of the ground truth (default %(default)s m)')
    parser.add_argument('--overwrite', action='store_true',
                        help='replace the output bag (only once the new one is complete)')
    parser.add_argument('--skip-missing-images', action='store_true',
                        help='convert a drive with missing image_02 PNGs, leaving those '
                        'frames out (logged, and listed in the bag metadata); default: error')
    parser.add_argument('--no-progress', action='store_true', help='no progress bar')
    return parser


def main(argv=None):
    args = build_parser().parse_args(argv)
    logging.basicConfig(level=logging.INFO, format='[kitti2bag] %(levelname)s: %(message)s')
    if not 1 <= args.jpeg_quality <= 100:
        print('[kitti2bag] error: --jpeg-quality must be 1-100', file=sys.stderr)
        return 2
    options = ConversionOptions(
        compress=args.compress, jpeg_quality=args.jpeg_quality, lidar=args.lidar,
        ego_speed_from=args.ego_speed_from, ego_speed_mps=args.ego_speed,
        mount=CameraMount(to_bumper_m=args.camera_to_bumper), overwrite=args.overwrite,
        progress=not args.no_progress, skip_missing_images=args.skip_missing_images)
    try:
        report = convert_drive(args.drive_dir, args.output, options)
    except (KittiFormatError, BagExistsError, ValueError) as error:
        print(f'[kitti2bag] error: {error}', file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f'[kitti2bag] interrupted; {args.output} not written', file=sys.stderr)
        return 130
    counts = ', '.join(f'{topic} {count}' for topic, count in report.counts.items())
    print(f'[kitti2bag] wrote {report.bag_dir}: {report.frames} frames in '
          f'{report.seconds:.1f} s ({report.frames_per_second:.1f} frames/s); {counts}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
