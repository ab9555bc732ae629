# SPDX-License-Identifier: Apache-2.0
"""The ranging parameters in one table, shared by the node and the evaluation tool.

Each entry: (name, default, description). `from_values` turns a {name: value} dict (ROS
parameters, or config/params.yaml) into a CameraMount and a RangingConfig, raising
ValueError that names the parameter when a value cannot work.
"""
from pathlib import Path

from safedrive_common.params import file_section
from safedrive_ranging.camera_model import CameraMount
from safedrive_ranging.ranging import METHODS, RangingConfig

MOUNT = CameraMount()
CONFIG = RangingConfig()

PARAMETERS = (
    ('method', CONFIG.method,
     f'depth estimate, one of {METHODS}: fused = road plane + class height (default), '
     "road_plane = the paper's flat-road estimate alone"),
    ('camera_height_m', MOUNT.camera_height_m,
     'height of the camera optical centre above the road [m] (KITTI: 1.65)'),
    ('camera_to_bumper_m', MOUNT.camera_to_bumper_m,
     'distance from the camera forward to the front bumper [m] (KITTI: 1.65, assumed)'),
    ('camera_lateral_offset_m', MOUNT.camera_lateral_offset_m,
     'camera optical centre left of the vehicle centre line [m] (negative: right)'),
    ('camera_pitch_rad', MOUNT.pitch_rad,
     'camera pitch relative to the road [rad], positive looking down'),
    ('camera_roll_rad', MOUNT.roll_rad,
     'camera roll about its optical axis relative to the road [rad]'),
    ('box_bottom', CONFIG.box_bottom,
     "what a box's bottom edge is: visible = the object's lowest visible point (detector "
     "boxes: a vehicle's wheels, its overhang behind the near face), near_face = the near "
     "face's road line (boxes projected from 3D boxes, KITTI tracking labels)"),
    ('max_range_m', CONFIG.max_range_m,
     'objects farther than this get STATUS_BEYOND_MAX_RANGE [m]'),
    ('cut_off_margin_px', CONFIG.cut_off_margin_px,
     'a box bottom this close to the image bottom may hide its road contact: '
     'STATUS_CUT_OFF_BOTTOM, ranged from its size [px] (detectors stop 3-10 px short)'),
    ('side_margin_px', CONFIG.side_margin_px,
     'a box edge this close to the image top or side is cut there [px]'),
    ('road_height_std_m', CONFIG.road_height_std_m,
     'fused: expected road height deviation under a near object [m]'),
    ('road_grade_std_rad', CONFIG.road_grade_std_rad,
     'fused: horizon (pitch + grade) uncertainty of a frame when not estimated [rad]'),
    ('row_std_px', CONFIG.row_std_px,
     "fused: road contact row vs the frame's horizon (bumps, box edge) [px]"),
    ('box_edge_std_px', CONFIG.box_edge_std_px,
     'fused: pixel noise of one box edge for the size cues [px]'),
    ('robust_scale', CONFIG.robust_scale,
     'fused: a cue this many sigmas off the others loses half its weight'),
    ('class_switch_penalty', CONFIG.class_switch_penalty,
     'fused: chi^2 cost of ranging a vehicle with another vehicle prior'),
    ('sigma_scale', CONFIG.sigma_scale,
     'factor on the cue-derived sigma (calibration, see README)'),
    ('cut_off_sigma_factor', CONFIG.cut_off_sigma_factor,
     'sigma factor for boxes cut off at the bottom (calibration)'),
    ('truncated_sigma_factor', CONFIG.truncated_sigma_factor,
     'sigma factor for boxes truncated at an image side (calibration)'),
    ('truncated_length_share', CONFIG.truncated_length_share,
     'sigma of a side-truncated box: plus this share of its class length'),
    ('far_sigma_factor', CONFIG.far_sigma_factor,
     'sigma factor at 50 m (falls linearly from 1 at 25 m; calibration)'),
    ('longitudinal_std_floor_m', CONFIG.longitudinal_std_floor_m,
     'smallest reported longitudinal sigma [m]'),
    ('lateral_std_floor_m', CONFIG.lateral_std_floor_m,
     'smallest reported lateral sigma [m]'),
    ('estimate_pitch', True,
     'estimate the camera pitch in every frame from its objects (pitch.py); false: '
     'the calibrated camera_pitch_rad'),
    ('pitch_correlation_s', 1.0,
     'how long a pitch estimate stays informative (smoothing time constant) [s]'),
    ('frame_id', 'base_link', 'header.frame_id of ranged_objects (the vehicle frame)'),
)
DEFAULTS = {name: default for name, default, _ in PARAMETERS}
PARAMS_FILE = Path(__file__).resolve().parents[1] / 'config' / 'params.yaml'
NODE_NAME = 'ranging'
CONFIG_FIELDS = ('method', 'box_bottom', 'max_range_m', 'cut_off_margin_px', 'side_margin_px',
                 'road_height_std_m', 'road_grade_std_rad', 'row_std_px', 'box_edge_std_px',
                 'robust_scale', 'class_switch_penalty', 'sigma_scale',
                 'cut_off_sigma_factor', 'truncated_sigma_factor',
                 'truncated_length_share', 'far_sigma_factor',
                 'longitudinal_std_floor_m', 'lateral_std_floor_m')


def from_values(values):
    """(CameraMount, RangingConfig) from {name: value}; missing names take the defaults."""
    unknown = set(values) - set(DEFAULTS)
    if unknown:
        raise ValueError(f'unknown ranging parameters {sorted(unknown)}')
    v = {**DEFAULTS, **values}
    for name, value in v.items():
        expected = type(DEFAULTS[name])
        if expected is float and isinstance(value, int) and not isinstance(value, bool):
            v[name] = float(value)
        elif not isinstance(v[name], expected):
            raise ValueError(f'{name} = {value!r}; expected a {expected.__name__}')
    if not v['camera_height_m'] > 0:
        raise ValueError(f'camera_height_m = {v["camera_height_m"]}; expected > 0')
    mount = CameraMount(camera_height_m=v['camera_height_m'],
                        camera_to_bumper_m=v['camera_to_bumper_m'],
                        camera_lateral_offset_m=v['camera_lateral_offset_m'],
                        pitch_rad=v['camera_pitch_rad'], roll_rad=v['camera_roll_rad'])
    config = RangingConfig(**{name: v[name] for name in CONFIG_FIELDS})
    return mount, config


def load_params_file(path=PARAMS_FILE):
    """{name: value} of the ranging node in a ROS parameters YAML file ("/**:" or by name)."""
    return file_section(path, NODE_NAME)
