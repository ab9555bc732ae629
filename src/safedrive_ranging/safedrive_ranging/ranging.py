# SPDX-License-Identifier: Apache-2.0
"""Ranging of detection boxes: where on the road, relative to the front bumper, is each object.

Every box gives up to four estimates ("cues") of the camera depth d of its near face
(distance along the optical axis), each with a 1-sigma error in log-depth:
- road contact (the paper): the bottom edge's viewing ray meets the flat road. Its error is
  the row error of the contact (box edge, road bumps) plus the horizon's (pitch, grade),
  both times d / (fy h): it grows with distance. The horizon may be given per frame
  (pitch.py estimates it from the frame's objects).
- height: d = fy H / h_px against the class's effective height H (priors.py): the spread of
  heights in the class, the same fraction at every distance.
- width: d = fx W(t) / w_px, W(t) the class's effective width at the box's bearing t (the
  visible side widens off-axis boxes). Only for boxes cut off at the bottom (no height
  cue), never for boxes truncated at a side.
- top: only for a box whose bottom is cut off and whose class is taller than the camera:
  the top row's ray meets the height H.
Fusion is an inverse-variance mean in log-depth with Cauchy re-weighting, so a cue that
disagrees with the others beyond its spread loses its weight; the reported sigma grows
with the disagreement that remains. A vehicle box is also tried with the other vehicle
priors (Car/Van/Truck), at a penalty: a van called "Truck" takes the Van prior when its
cues agree only under it.

Cut off at the bottom: the road contact below the lowest visible road row (the image's
last row; detectors leave a margin above it, `cut_off_margin_px`, measured on real boxes),
so the road cue is only an upper bound; the distance comes from the size cues, capped by
that bound, never the bound itself.

Lateral: the box's outer edge (the one farther from the camera's line of sight) is the
corner of the object's near face; its inner edge may instead be the far end of the visible
side. The near face's centre is therefore taken half a face width inside the outer edge,
the width being the measured one or the class's typical width, whichever is smaller. A box
that straddles the line of sight shows no side: its centre is the bottom edge's midpoint.
A box truncated at the image side has lost its outer edge: half the class width outside
its inner edge.

All functions are vectorised over the boxes of one frame.
"""
from dataclasses import dataclass, field

import numpy as np

from safedrive_common.ranging_noise import FACE_WIDTH_SHARE, LATERAL_STD_FLOOR_M
from safedrive_msgs.msg import RangedObject
from safedrive_ranging.priors import CLASS_PRIORS, ClassPrior, GENERIC_PRIOR  # noqa: F401

STATUS_OK = RangedObject.STATUS_OK
STATUS_ABOVE_HORIZON = RangedObject.STATUS_ABOVE_HORIZON
STATUS_CUT_OFF_BOTTOM = RangedObject.STATUS_CUT_OFF_BOTTOM
STATUS_BEYOND_MAX_RANGE = RangedObject.STATUS_BEYOND_MAX_RANGE
STATUS_INVALID_BOX = RangedObject.STATUS_INVALID_BOX
STATUS_TRUNCATED_SIDE = RangedObject.STATUS_TRUNCATED_SIDE
STATUS_NAMES = {STATUS_OK: 'ok', STATUS_ABOVE_HORIZON: 'above_horizon',
                STATUS_CUT_OFF_BOTTOM: 'cut_off_bottom',
                STATUS_BEYOND_MAX_RANGE: 'beyond_max_range', STATUS_INVALID_BOX: 'invalid_box',
                STATUS_TRUNCATED_SIDE: 'truncated_side'}
CUE_ROAD = RangedObject.CUE_ROAD_CONTACT
CUE_HEIGHT = RangedObject.CUE_HEIGHT
CUE_WIDTH = RangedObject.CUE_WIDTH
CUE_TOP = RangedObject.CUE_TOP
CUE_BITS = (CUE_ROAD, CUE_HEIGHT, CUE_WIDTH, CUE_TOP)

METHODS = ('fused', 'road_plane')
BOX_BOTTOMS = ('visible', 'near_face')
VEHICLE_HYPOTHESES = ('Car', 'Van', 'Truck')
# Cheaper class switches, as a share of class_switch_penalty: a detector's "Truck" is
# COCO's truck, which also fires on vans and pickups (safedrive_detect's class map), so a
# Truck box that fits a van is likely one.
SWITCH_PENALTY_SHARE = {('Truck', 'Van'): 1 / 6, ('Truck', 'Car'): 2 / 3}
# Invalid-box reasons, for the node's once-per-kind log line.
INVALID_NOT_FINITE = 'not finite'
INVALID_EMPTY = 'empty (x2 <= x1 or y2 <= y1)'
INVALID_OUTSIDE = 'outside the image'


@dataclass(frozen=True)
class RangingConfig:
    method: str = 'fused'
    max_range_m: float = 80.0           # beyond: STATUS_BEYOND_MAX_RANGE
    # A box bottom this close to the image's last row may hide its road contact: detector
    # boxes of cars whose contact is below the image stop 3-10 px short of it (YOLOv4-tiny,
    # drive 0052 against the lidar; README).
    cut_off_margin_px: float = 12.0
    side_margin_px: float = 2.0         # a box edge this close to a side/top is cut there
    road_height_std_m: float = 0.05     # road under an object vs the plane, near
    # Horizon (pitch + grade) uncertainty of one frame when it is not estimated: the
    # frame-to-frame spread of the horizon on the even tracking sequences, 6 px = 8 mrad.
    road_grade_std_rad: float = 0.008
    # Contact row vs the frame's horizon: within-frame spread of the label boxes' rows on the
    # even tracking sequences (std 6.9 px, MAD 3 px; heavy-tailed: bumps, occlusion).
    row_std_px: float = 8.0
    box_edge_std_px: float = 2.0        # pixel noise of one box edge (size cues)
    robust_scale: float = 2.5           # Cauchy scale of the cue re-weighting [sigma]
    class_switch_penalty: float = 6.0   # chi^2 cost of trying another vehicle prior
    width_class_max_tan: float = 0.1    # the width is class evidence this near the axis
    # Calibration of the reported sigma (fitted on the even tracking sequences): a factor
    # on the cues' sigma, and a floor on longitudinal and lateral.
    sigma_scale: float = 0.8
    # ... times these where the box is cut (the 68th percentile of |error| / sigma on the
    # even tracking sequences: 0.6 at the bottom with the width memory, 0.4-1.5 at a side),
    # and for a box truncated at a side, plus this share of its class length (the part out
    # of view may hold the near face: +0.7 m median error at 0-10 m).
    cut_off_sigma_factor: float = 0.7
    truncated_sigma_factor: float = 1.0
    truncated_length_share: float = 0.3
    # Far, the cue sigmas come out wide (68th percentile 0.8 at 30-50 m): the factor falls
    # linearly from 1 at 25 m to this at 50 m.
    far_sigma_factor: float = 0.8
    longitudinal_std_floor_m: float = 0.15
    lateral_std_floor_m: float = LATERAL_STD_FLOOR_M
    # What a box bottom is (range_boxes): 'near_face' (3D labels; the default detector's
    # 640x192 boxes of near cars on drive 0052 too) | 'visible' (boxes ending at the wheels:
    # the detector at 832x256 on drive 0052, README).
    box_bottom: str = 'near_face'
    outside_tolerance: float = 1.0      # box edge beyond the image by this share of it
    class_priors: dict = field(default_factory=lambda: dict(CLASS_PRIORS))

    def __post_init__(self):
        if self.method not in METHODS:
            raise ValueError(f'method {self.method!r}; expected one of {METHODS}')
        if self.box_bottom not in BOX_BOTTOMS:
            raise ValueError(f'box_bottom {self.box_bottom!r}; expected one of {BOX_BOTTOMS}')
        for name in ('max_range_m', 'road_height_std_m', 'road_grade_std_rad',
                     'box_edge_std_px', 'row_std_px', 'robust_scale', 'sigma_scale',
                     'cut_off_sigma_factor', 'truncated_sigma_factor', 'far_sigma_factor'):
            if not getattr(self, name) > 0:
                raise ValueError(f'{name} = {getattr(self, name)}; expected > 0')
        for name in ('cut_off_margin_px', 'side_margin_px', 'class_switch_penalty',
                     'truncated_length_share',
                     'longitudinal_std_floor_m', 'lateral_std_floor_m', 'outside_tolerance'):
            if not getattr(self, name) >= 0:
                raise ValueError(f'{name} = {getattr(self, name)}; expected >= 0')


@dataclass
class RangingResult:
    """Per box (arrays of length N). Distances are NaN where status says they are unknown."""

    status: np.ndarray          # uint8, STATUS_*
    longitudinal_m: np.ndarray  # vehicle x of the near face's centre
    lateral_m: np.ndarray       # vehicle y of the near face's centre
    left_ground_m: np.ndarray   # (N, 2) vehicle (x, y) of the bottom-left box corner
    right_ground_m: np.ndarray  # (N, 2) vehicle (x, y) of the bottom-right box corner
    depth_m: np.ndarray         # camera depth used
    road_depth_m: np.ndarray    # road-plane cue (NaN: no ground hit)
    height_depth_m: np.ndarray  # object-height cue (NaN: cut box)
    longitudinal_std_m: np.ndarray = None  # 1 sigma
    lateral_std_m: np.ndarray = None
    width_m: np.ndarray = None             # object width at its range (or the prior)
    cues_used: np.ndarray = None           # uint8 CUE_* bits
    class_used: list = None                # prior used per box (a vehicle may switch)
    unknown_classes: tuple = ()            # class names that had no prior
    invalid_reasons: tuple = ()            # why boxes were invalid (distinct)
    contact_row_px: np.ndarray = None      # the row taken as the near face's road line

    def __post_init__(self):
        n = len(self.status)
        for name in ('longitudinal_std_m', 'lateral_std_m', 'width_m'):
            if getattr(self, name) is None:
                setattr(self, name, np.full(n, np.nan))
        if self.cues_used is None:
            self.cues_used = np.zeros(n, np.uint8)

    def __len__(self):
        return len(self.status)


def range_boxes(camera, boxes, class_names, config=RangingConfig(), horizon_offset_px=None,
                horizon_std_px=None, width_m=None, width_std_m=None):
    """Range (N, 4) boxes (x1, y1, x2, y2 pixels) of classes `class_names` (KITTI names).

    `camera` is a camera_model.CameraModel; its image_size, when known, is used to flag
    boxes cut off by the image border. `horizon_offset_px` (scalar or (N,)): how many rows
    lower than calibrated the road's horizon is in this frame (camera pitched up), with
    1-sigma `horizon_std_px`; by default 0 and fy * road_grade_std_rad. `width_m` and
    `width_std_m` ((N,), NaN = unknown): each object's own width where known (memory.py),
    used instead of the class's.

    config.box_bottom says what a box's bottom edge is: 'near_face' (the near face's road
    line: boxes projected from 3D boxes, as KITTI's tracking labels are) or 'visible' (the
    object's lowest visible point, as a detector's box: for a vehicle its wheels' contact,
    the class's overhang behind the near face; 0.9 m at 5 m is 20 px). A 'visible' bottom
    is moved to the near face's row at the estimated depth, twice.
    """
    args = (camera, boxes, class_names, config, horizon_offset_px, horizon_std_px,
            width_m, width_std_m)
    result = _range(*args)
    if config.box_bottom != 'visible':
        return result
    overhang = np.array([p.overhang_m for p in _priors_of(result.class_used, config)])
    fh = camera.focal_y * camera.mount.camera_height_m
    for _ in range(2):
        depth = result.depth_m
        with np.errstate(invalid='ignore', divide='ignore'):
            shift = fh * (1.0 / depth - 1.0 / (depth + overhang))
        shift = np.where(np.isfinite(shift) & (depth > 0), shift, 0.0)
        result = _range(*args, bottom_shift_px=shift)
    return result


def _range(camera, boxes, class_names, config, horizon_offset_px, horizon_std_px, width_m,
           width_std_m, bottom_shift_px=None):
    boxes = np.asarray(boxes, float).reshape(-1, 4)
    n = len(boxes)
    if len(class_names) != n:
        raise ValueError(f'{len(class_names)} class names for {n} boxes')
    geometry = _box_geometry(camera, boxes, config)
    geometry['own_width'] = np.full((2, n), np.nan) if width_m is None else \
        np.array([np.broadcast_to(width_m, (n,)), np.broadcast_to(width_std_m, (n,))], float)
    if bottom_shift_px is not None:  # the near face's road line, below the visible bottom
        geometry['clipped'][:, 3] += np.where(geometry['valid'], bottom_shift_px, 0.0)
    x1, y1, x2, y2 = geometry['clipped'].T
    status = np.full(n, STATUS_OK, dtype=np.uint8)
    valid = geometry['valid']
    status[~valid] = STATUS_INVALID_BOX

    offset = np.zeros(n) if horizon_offset_px is None else \
        np.broadcast_to(np.asarray(horizon_offset_px, float), (n,)).copy()
    offset_std = np.full(n, camera.focal_y * config.road_grade_std_rad) \
        if horizon_std_px is None else np.broadcast_to(np.asarray(horizon_std_px, float), (n,))
    bottom_mid = np.column_stack([(x1 + x2) / 2, y2 - offset])
    road_depth = camera.road_depth(bottom_mid)
    road_depth[~valid] = np.nan
    # d(ln d)/d(row): how a row error moves the road cue, here, for this camera.
    with np.errstate(invalid='ignore', divide='ignore'):
        per_row = np.abs(np.log(camera.road_depth(bottom_mid + [0.0, 1.0])) - np.log(road_depth))
    road_row_std = np.hypot(config.row_std_px, offset_std)
    road_s = np.hypot(per_row * road_row_std,
                      config.road_height_std_m / camera.mount.camera_height_m)

    cut = geometry['cut']
    status[valid & np.isnan(road_depth) & ~cut['bottom']] = STATUS_ABOVE_HORIZON
    status[(status == STATUS_OK) & cut['bottom']] = STATUS_CUT_OFF_BOTTOM
    side = cut['left'] | cut['right']
    status[(status == STATUS_OK) & side] = STATUS_TRUNCATED_SIDE

    known = np.array([name in config.class_priors for name in class_names], bool)
    unknown = tuple(sorted({name for name, k in zip(class_names, known) if not k}))
    priors = [config.class_priors.get(name, GENERIC_PRIOR) for name in class_names]

    road_cue = (np.log(road_depth), road_s)
    road_cue[0][cut['bottom']] = np.nan  # only a bound there
    if config.method == 'road_plane':
        log_depth, log_std, cues = road_cue[0], road_cue[1], \
            np.where(np.isfinite(road_cue[0]), CUE_ROAD, 0).astype(np.uint8)
        class_used = list(class_names)
        height_depth = np.full(n, np.nan)
    else:
        log_depth, log_std, cues, class_used, height_depth = _fuse_with_hypotheses(
            camera, geometry, priors, class_names, known, road_cue, config)

    # Cut off at the bottom: the contact is at or below the box bottom's road point.
    bound = road_depth.copy()
    bound[~cut['bottom']] = np.nan
    depth = np.exp(log_depth)
    capped = np.isfinite(bound) & (~np.isfinite(depth) | (depth > bound))
    no_size = cut['bottom'] & ~np.isfinite(depth) & np.isfinite(bound)
    nearest = camera.mount.camera_to_bumper_m + 0.5  # nothing ranged nearer than this
    depth[capped] = bound[capped]
    # With no size cue at all, the bound says only "between the bumper and the bound".
    depth[no_size] = (bound[no_size] + nearest) / 2
    log_std[no_size] = np.log(np.maximum(bound[no_size], nearest * 1.01) / nearest) / 3.5
    log_std[capped & ~no_size] = np.maximum(log_std[capped & ~no_size], road_s[capped & ~no_size])
    depth[cut['bottom']] = np.maximum(depth[cut['bottom']], nearest)
    ranged = (status != STATUS_INVALID_BOX) & (status != STATUS_ABOVE_HORIZON)
    depth[~ranged] = np.nan

    left = camera.ray_depth_to_vehicle(np.column_stack([x1, y2]), depth)[:, :2]
    right = camera.ray_depth_to_vehicle(np.column_stack([x2, y2]), depth)[:, :2]
    width_prior = np.array([p.width_m for p in _priors_of(class_used, config)])
    lateral = near_face_lateral(left[:, 1], right[:, 1], width_prior, camera.center_vehicle[1])
    # A box far wider than its class seen from this bearing: a side faces us (crossing,
    # parked across), whose centre is the box's middle, not a rear face at its outer edge.
    side_on = _side_on(camera, geometry, depth, class_used, config)
    lateral = np.where(side_on, (left[:, 1] + right[:, 1]) / 2, lateral)
    lateral = np.where(cut['left'] & ~cut['right'], right[:, 1] + width_prior / 2, lateral)
    lateral = np.where(cut['right'] & ~cut['left'], left[:, 1] - width_prior / 2, lateral)
    longitudinal = (left[:, 0] + right[:, 0]) / 2
    status[(status == STATUS_OK) & (longitudinal > config.max_range_m)] = \
        STATUS_BEYOND_MAX_RANGE

    factor = np.where(cut['left'] | cut['right'], config.truncated_sigma_factor,
                      np.where(cut['bottom'], config.cut_off_sigma_factor, 1.0))
    lengths = np.array([p.length_m for p in _priors_of(class_used, config)])
    lon_std, lat_std = _sigmas(camera, geometry, depth, log_std * factor, cut, width_prior,
                               lengths, config)
    with np.errstate(invalid='ignore'):
        width = np.where(side, width_prior, (x2 - x1) * depth / camera.K[0, 0])
    width[~ranged] = np.nan
    cues[~ranged] = 0
    return RangingResult(status=status, longitudinal_m=longitudinal, lateral_m=lateral,
                         left_ground_m=left, right_ground_m=right, depth_m=depth,
                         road_depth_m=road_depth, height_depth_m=height_depth,
                         longitudinal_std_m=lon_std, lateral_std_m=lat_std, width_m=width,
                         cues_used=cues, class_used=class_used, unknown_classes=unknown,
                         invalid_reasons=geometry['reasons'], contact_row_px=y2.copy())


def _side_on(camera, geometry, depth, class_used, config):
    x1, _, x2, _ = geometry['clipped'].T
    fx, cx = camera.K[0, 0], camera.K[0, 2]
    straddles = (x1 - cx) * (x2 - cx) < 0
    tan_bearing = np.where(straddles, 0.0, np.minimum(np.abs(x1 - cx), np.abs(x2 - cx)) / fx)
    priors = _priors_of(class_used, config)
    expected = np.array([p.width_at(t) + 2 * p.width_std_at(t)
                         for p, t in zip(priors, tan_bearing)])
    with np.errstate(invalid='ignore'):
        measured = (x2 - x1) * depth / fx
    cut = geometry['cut']
    return (measured > expected) & ~cut['left'] & ~cut['right']


def _priors_of(names, config):
    return [config.class_priors.get(name, GENERIC_PRIOR) for name in names]


def _box_geometry(camera, boxes, config):
    """Validity, the box clipped to the image, and where it is cut by the image border."""
    n = len(boxes)
    finite = np.all(np.isfinite(boxes), axis=1)
    safe = np.where(finite[:, None], boxes, 0.0)  # keeps NaN out of the arithmetic
    x1, y1, x2, y2 = safe.T
    nonempty = (x2 > x1) & (y2 > y1)
    reasons = set()
    if (~finite).any():
        reasons.add(INVALID_NOT_FINITE)
    if (finite & ~nonempty).any():
        reasons.add(INVALID_EMPTY)
    valid = finite & nonempty
    no_cut = np.zeros(n, bool)
    cut = {'bottom': no_cut.copy(), 'top': no_cut.copy(), 'left': no_cut.copy(),
           'right': no_cut.copy()}
    if camera.image_size is not None:
        width, height = camera.image_size
        last_x, last_y = width - 1.0, height - 1.0
        tol_x, tol_y = config.outside_tolerance * width, config.outside_tolerance * height
        # No overlap with the image, or an edge far beyond it: not a detection of anything
        # this camera sees.
        outside = valid & ((x2 <= 0) | (y2 <= 0) | (x1 >= last_x) | (y1 >= last_y)
                           | (x1 < -tol_x) | (y1 < -tol_y) | (x2 > last_x + tol_x)
                           | (y2 > last_y + tol_y))
        if outside.any():
            reasons.add(INVALID_OUTSIDE)
        valid &= ~outside
        x1, x2 = np.clip(x1, 0, last_x), np.clip(x2, 0, last_x)
        y1, y2 = np.clip(y1, 0, last_y), np.clip(y2, 0, last_y)
        cut['bottom'] = valid & (y2 >= last_y - config.cut_off_margin_px)
        cut['top'] = valid & (y1 <= config.side_margin_px)
        cut['left'] = valid & (x1 <= config.side_margin_px)
        cut['right'] = valid & (x2 >= last_x - config.side_margin_px)
    clipped = np.column_stack([x1, y1, x2, y2])
    clipped[~valid] = 0.0
    return {'valid': valid, 'clipped': clipped, 'cut': cut, 'reasons': tuple(sorted(reasons))}


def _size_cues(camera, geometry, priors, config):
    """(log-depth, log-sigma) of the height, width and top cues; NaN where not usable."""
    x1, y1, x2, y2 = geometry['clipped'].T
    cut, valid = geometry['cut'], geometry['valid']
    edge = config.box_edge_std_px
    h = np.array([p.height_m for p in priors])
    h_std = np.array([p.height_std_m for p in priors])
    height_px, width_px = y2 - y1, x2 - x1
    with np.errstate(divide='ignore', invalid='ignore'):
        height_l = np.log(camera.focal_y * h / height_px)
        height_s = np.hypot(h_std / h, np.sqrt(2) * edge / height_px)
    height_l[~valid | cut['top'] | cut['bottom']] = np.nan

    cx, fx = camera.K[0, 2], camera.K[0, 0]
    straddles = (x1 - cx) * (x2 - cx) < 0
    tan_bearing = np.where(straddles, 0.0,
                           np.minimum(np.abs(x1 - cx), np.abs(x2 - cx)) / fx)
    w = np.array([p.width_at(t) for p, t in zip(priors, tan_bearing)])
    w_std = np.array([p.width_std_at(t) for p, t in zip(priors, tan_bearing)])
    own, own_std = geometry['own_width']
    known = np.isfinite(own) & np.isfinite(own_std) & (own > 0) & (own_std > 0)
    w, w_std = np.where(known, own, w), np.where(known, own_std, w_std)
    with np.errstate(divide='ignore', invalid='ignore'):
        width_l = np.log(fx * w / width_px)
        width_s = np.hypot(w_std / w, np.sqrt(2) * edge / width_px)
    width_l[~valid | cut['left'] | cut['right']] = np.nan
    # In the depth only where the box has no height cue (bottom cut off): a box's width
    # holds a side of unknown length (cars at an angle, turning, parked across), a heavy
    # tail that made the fused estimate worse than the height cue alone on the even
    # tracking sequences (30-40 m: RMSE 4.9 m against 3.4 m). Near the axis it still tells
    # a van from a truck: class evidence (see _fuse_with_hypotheses).
    class_width = np.where((tan_bearing < config.width_class_max_tan) & ~known, width_l,
                           np.nan)
    width_l = np.where(cut['bottom'], width_l, np.nan)
    # Top: the top row's ray reaches the object's height (only for bottom-cut boxes of
    # classes taller than the camera; a lower roof's box top is its far edge).
    z0 = camera.center_vehicle[2]
    top_px = np.column_stack([(x1 + x2) / 2, y1])
    rays = np.column_stack([top_px, np.ones(len(top_px))]) @ camera.K_inv.T
    dz = rays @ camera.R_ref_from_vehicle[:, 2]
    dz_per_row = camera.K_inv[1, 1] * camera.R_ref_from_vehicle[1, 2]
    with np.errstate(divide='ignore', invalid='ignore'):
        top_d = (h - z0) / dz
        top_l = np.log(top_d)
        top_s = np.hypot(h_std / np.abs(h - z0), np.abs(dz_per_row / dz) * edge)
    usable = valid & cut['bottom'] & ~cut['top'] & (h - z0 > 0.3) & (top_d > 0)
    top_l[~usable] = np.nan
    return (height_l, height_s), (width_l, width_s), (top_l, top_s), (class_width, width_s)


def _fuse_with_hypotheses(camera, geometry, priors, class_names, known, road_cue, config):
    """Robust fusion under the box's own class prior and, for vehicles, the others."""
    n = len(priors)
    best = None
    hypotheses = [None] + [name for name in VEHICLE_HYPOTHESES]
    for hypothesis in hypotheses:
        if hypothesis is None:
            trial, penalty = priors, np.zeros(n)
        else:
            switch = np.array([known[i] and class_names[i] in VEHICLE_HYPOTHESES
                               and class_names[i] != hypothesis for i in range(n)])
            if not switch.any():
                continue
            trial = [config.class_priors.get(hypothesis, priors[i]) if switch[i] else priors[i]
                     for i in range(n)]
            share = np.array([SWITCH_PENALTY_SHARE.get((name, hypothesis), 1.0)
                              for name in class_names])
            penalty = np.where(switch, config.class_switch_penalty * share, np.inf)
        height, width, top, class_width = _size_cues(camera, geometry, trial, config)
        cues = np.column_stack([road_cue[0], height[0], width[0], top[0]])
        sigmas = np.column_stack([road_cue[1], height[1], width[1], top[1]])
        log_depth, log_std, chi2, used = robust_fuse(cues, sigmas, config.robust_scale)
        # How well the box's width fits this class at the fused depth (Cauchy loss).
        with np.errstate(invalid='ignore'):
            r2 = ((class_width[0] - log_depth) / class_width[1]) ** 2
        scale2 = config.robust_scale ** 2
        cost = chi2 + np.nan_to_num(scale2 * np.log1p(r2 / scale2)) + penalty
        if best is None:
            best = {'cost': cost, 'log_depth': log_depth, 'log_std': log_std, 'used': used,
                    'height': np.exp(height[0]), 'class': list(class_names)}
            continue
        better = cost < best['cost']
        for key, value in (('cost', cost), ('log_depth', log_depth), ('log_std', log_std),
                           ('used', used), ('height', np.exp(height[0]))):
            best[key] = np.where(better if value.ndim == 1 else better[:, None],
                                 value, best[key])
        best['class'] = [hypothesis if b else c for b, c in zip(better, best['class'])]
    bits = np.zeros(n, np.uint8)
    for k, bit in enumerate(CUE_BITS):
        bits[best['used'][:, k]] |= bit
    return best['log_depth'], best['log_std'], bits, best['class'], best['height']


def robust_fuse(cues, sigmas, scale=2.5, iterations=6):
    """Robust inverse-variance mean of (N, K) cues (NaN = absent) with sigmas.

    Returns (mean, sigma, chi2, used): a Cauchy weight 1 / (1 + (r / scale)^2) on each cue's
    normalised residual r; sigma from the weighted information, inflated by the
    disagreement left (reduced chi^2 when above 1); used: cues that kept at least a third of
    their weight.
    """
    present = np.isfinite(cues) & np.isfinite(sigmas) & (sigmas > 0)
    values = np.where(present, cues, 0.0)
    info = np.where(present, 1.0 / np.where(present, sigmas, 1.0) ** 2, 0.0)
    robust = present.astype(float)
    mean = np.full(len(cues), np.nan)
    for _ in range(iterations):
        w = info * robust
        total = w.sum(axis=1)
        with np.errstate(invalid='ignore', divide='ignore'):
            mean = (w * values).sum(axis=1) / total
            r = (values - mean[:, None]) * np.sqrt(info)
        robust = np.where(present, 1.0 / (1.0 + (np.nan_to_num(r) / scale) ** 2), 0.0)
    w = info * robust
    total = w.sum(axis=1)
    count = present.sum(axis=1)
    with np.errstate(invalid='ignore', divide='ignore'):
        sigma = 1.0 / np.sqrt(total)
        chi2 = (info * (values - mean[:, None]) ** 2 * present).sum(axis=1)
        reduced = np.where(count > 1, (w * (values - mean[:, None]) ** 2).sum(axis=1)
                           / np.maximum(total * sigma ** 2, 1e-12) / np.maximum(count - 1, 1),
                           1.0)
    sigma = sigma * np.sqrt(np.maximum(reduced, 1.0))
    mean[count == 0] = np.nan
    sigma[count == 0] = np.nan
    # chi2 of the robust fit: Cauchy loss, so one wild cue costs little (log growth).
    with np.errstate(invalid='ignore'):
        r2 = info * (values - mean[:, None]) ** 2
        chi2 = (np.where(present, scale ** 2 * np.log1p(r2 / scale ** 2), 0.0)).sum(axis=1)
    used = present & (robust > 1 / 3)
    return mean, sigma, chi2, used


def _sigmas(camera, geometry, depth, log_std, cut, width_prior, lengths, config):
    """1-sigma longitudinal and lateral errors from the depth's and the box's."""
    x1, _, x2, y2 = geometry['clipped'].T
    fx = camera.K[0, 0]
    far = np.clip((depth - 25.0) / 25.0, 0.0, 1.0)
    scale = config.sigma_scale * (1.0 - far * (1.0 - config.far_sigma_factor))
    side = cut['left'] | cut['right']
    hidden = np.where(side, config.truncated_length_share * lengths, 0.0)
    lon = np.sqrt((depth * log_std * scale) ** 2 + hidden ** 2
                  + config.longitudinal_std_floor_m ** 2)
    cx = camera.K[0, 2]
    tan_bearing = np.abs((x1 + x2) / 2 - cx) / fx
    face = FACE_WIDTH_SHARE * width_prior  # where on the near face the centre is
    face = np.where(cut['left'] | cut['right'], 0.5 * width_prior, face)
    lat = np.sqrt((tan_bearing * lon) ** 2 + (depth * config.box_edge_std_px / fx) ** 2
                  + face ** 2 + config.lateral_std_floor_m ** 2)
    lon[~np.isfinite(depth)] = np.nan
    lat[~np.isfinite(depth)] = np.nan
    return lon, lat


def near_face_lateral(left_y, right_y, width_m, camera_y):
    """Vehicle y of the near face's centre from the box's bottom corners at object depth.

    left_y >= right_y (image left is vehicle left). NaN width: the corners' midpoint.
    """
    midpoint = (left_y + right_y) / 2
    face_width = np.fmin(left_y - right_y, width_m)  # fmin: NaN width -> measured width
    inside_left = left_y - face_width / 2    # object left of the camera: left edge is outer
    inside_right = right_y + face_width / 2  # object right of the camera
    return np.where(right_y > camera_y, inside_left,
                    np.where(left_y < camera_y, inside_right, midpoint))
