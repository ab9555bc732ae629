# SPDX-License-Identifier: Apache-2.0
"""The egomotion parameters in one table, shared by the node and the evaluation tool.

Each entry: (name, default, description). `from_values` turns a {name: value} dict (ROS
parameters, or config/params.yaml) into an EgoMotionConfig and the node's own settings,
raising ValueError that names the parameter when a value cannot work.
"""
from dataclasses import dataclass, fields
from pathlib import Path

from safedrive_common.params import file_section
from safedrive_egomotion.egomotion import EgoMotionConfig, validate_config

CONFIG = EgoMotionConfig()

ESTIMATOR_PARAMETERS = (
    ('camera_height_m', CONFIG.camera_height_m,
     'camera optical centre above the road [m]: the metric scale (KITTI: 1.65)'),
    ('camera_height_std_m', CONFIG.camera_height_std_m,
     'uncertainty of that height (load, tyres) [m]; part of speed_std_mps'),
    ('camera_pitch_rad', CONFIG.camera_pitch_rad,
     'calibrated camera pitch to the road [rad], positive looking down: the pitch prior'),
    ('camera_pitch_std_rad', CONFIG.camera_pitch_std_rad,
     'how far the pitch may be off that calibration (body pitch) [rad]'),
    ('pitch_change_std_rad', CONFIG.pitch_change_std_rad,
     'expected pitch change between two frames (bumps) [rad]'),
    ('camera_roll_rad', CONFIG.camera_roll_rad,
     'calibrated camera roll to the road about the optical axis [rad]: the roll prior'),
    ('camera_roll_std_rad', CONFIG.camera_roll_std_rad,
     'how far the road may be tilted sideways against it (cross-slope, body roll) [rad]'),
    ('downscale_levels', CONFIG.downscale_levels,
     'the image is halved this often before tracking (1: 621x188 for KITTI)'),
    ('road_max_distance_m', CONFIG.road_max_distance_m,
     'road features are looked for nearer than this [m]'),
    ('road_min_distance_m', CONFIG.road_min_distance_m,
     'and farther than this (a hood or bumper in view) [m]'),
    ('road_half_width_m', CONFIG.road_half_width_m,
     'and within this lateral distance of the camera [m]'),
    ('box_margin_px', CONFIG.box_margin_px,
     'detection boxes are masked out grown by this margin [camera px]'),
    ('max_features', CONFIG.max_features, 'corners tracked per frame at most'),
    ('feature_quality', CONFIG.feature_quality,
     'Shi-Tomasi quality level, relative to the strongest corner'),
    ('min_feature_distance_px', CONFIG.min_feature_distance_px,
     'minimum spacing of corners [processed px]'),
    ('min_texture', CONFIG.min_texture,
     'Lucas-Kanade minEigThreshold: flatter corners are not tracked'),
    ('lk_window_px', CONFIG.lk_window_px, 'Lucas-Kanade window [processed px]'),
    ('lk_levels', CONFIG.lk_levels, 'Lucas-Kanade pyramid levels'),
    ('max_forward_backward_px', CONFIG.max_forward_backward_px,
     'a track is kept when tracking back lands this close to its start [processed px]'),
    ('noise_px', CONFIG.noise_px,
     'tracking noise of one point, 1 sigma [processed px]: the robust fit scale'),
    ('min_inliers', CONFIG.min_inliers, 'road features that must fit for a valid estimate'),
    ('min_inlier_fraction', CONFIG.min_inlier_fraction,
     'fraction of the tracked road features that must fit'),
    ('max_speed_std_mps', CONFIG.max_speed_std_mps,
     'a speed more uncertain than this (1 sigma) is published invalid [m/s]'),
    ('standstill_flow_px', CONFIG.standstill_flow_px,
     'median road flow below this means standstill [camera px]'),
    ('max_dt_s', CONFIG.max_dt_s, 'no estimate across a larger gap between images [s]'),
    ('max_speed_mps', CONFIG.max_speed_mps, 'faster estimates are implausible [m/s]'),
    ('max_acceleration_mps2', CONFIG.max_acceleration_mps2,
     'a speed change beyond this (plus 3 sigma) since the last valid estimate is '
     'implausible: invalid [m/s^2]'),
    ('reversal_min_speed_mps', CONFIG.reversal_min_speed_mps,
     'forward <-> reverse faster than this without a standstill between: invalid [m/s]'),
    ('direction_memory_s', CONFIG.direction_memory_s,
     'the driving direction is remembered this long without valid estimates [s]'),
)
NODE_PARAMETERS = (
    ('frame_id', 'base_link', 'frame of the published twist and egomotion'),
    ('use_detections', True,
     'mask the boxes of the latest detections (moving road users) out of the road'),
    ('detections_max_age_s', 0.5,
     'detections older than this (relative to the older image) are not used [s]'),
)
PARAMETERS = ESTIMATOR_PARAMETERS + NODE_PARAMETERS
DEFAULTS = {name: default for name, default, _ in PARAMETERS}
PARAMS_FILE = Path(__file__).resolve().parents[1] / 'config' / 'params.yaml'
NODE_NAME = 'egomotion'


@dataclass(frozen=True)
class NodeSettings:
    frame_id: str = 'base_link'
    use_detections: bool = True
    detections_max_age_s: float = 0.5


def from_values(values):
    """(EgoMotionConfig, NodeSettings) from {name: value}; missing names take defaults."""
    unknown = set(values) - set(DEFAULTS)
    if unknown:
        raise ValueError(f'unknown egomotion parameters {sorted(unknown)}')
    v = {**DEFAULTS, **values}
    for name, value in v.items():
        expected = type(DEFAULTS[name])
        if expected is float and isinstance(value, int) and not isinstance(value, bool):
            v[name] = float(value)
        elif not isinstance(value, expected) or (expected is int and isinstance(value, bool)):
            raise ValueError(f'{name} = {value!r}; expected a {expected.__name__}')
    config = EgoMotionConfig(**{f.name: v[f.name] for f in fields(EgoMotionConfig)})
    validate_config(config)
    if not v['detections_max_age_s'] >= 0:
        raise ValueError(f'detections_max_age_s = {v["detections_max_age_s"]}; expected >= 0')
    if not v['frame_id']:
        raise ValueError("frame_id = ''; expected a frame name (base_link)")
    return config, NodeSettings(v['frame_id'], v['use_detections'],
                                v['detections_max_age_s'])


def load_params_file(path=PARAMS_FILE):
    """{name: value} of the egomotion node in a ROS parameters YAML file ("/**:" or by name)."""
    return file_section(path, NODE_NAME)
