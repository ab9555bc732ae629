# SPDX-License-Identifier: Apache-2.0
"""Per-frame horizon (camera pitch to the road) from the frame's own objects.

Each whole object with a visible road contact says where the horizon must be for its
contact row and its box height to agree: with the class's effective height H its height
cue gives a depth d_h, and the flat road puts the contact of an object at d_h on a row
v(d_h); the difference to the box's bottom row is that object's horizon offset (rows;
positive: the road appears lower, the camera looks up more), with a variance from the
class's height spread and the row noise. Many objects give a robust (Cauchy-weighted)
estimate; it is smoothed over time by a mean-reverting (Ornstein-Uhlenbeck) filter whose
mean is the calibrated pitch, so without evidence it returns to the calibration.

Each object is then ranged with the horizon of the OTHER objects (and the past): its own
height cue must not pose as an independent road cue.
"""
from dataclasses import dataclass

import numpy as np

from safedrive_msgs.msg import RangedObjectArray
from safedrive_ranging.memory import WidthMemory
from safedrive_ranging.priors import GENERIC_PRIOR
from safedrive_ranging.ranging import range_boxes, STATUS_OK

PITCH_CALIBRATED = RangedObjectArray.PITCH_CALIBRATED
PITCH_ESTIMATED = RangedObjectArray.PITCH_ESTIMATED


@dataclass
class PitchEstimate:
    pitch_rad: float          # the camera's pitch to the road used for the frame
    pitch_std_rad: float
    source: int               # PITCH_*
    offset_px: float          # horizon rows below the calibrated one
    objects: int              # objects that gave evidence this frame


class HorizonEstimator:
    """Stateful: range the frames of one camera in time order."""

    def __init__(self, config, correlation_s=1.0, enabled=True, estimated_share=0.7,
                 remember_widths=True, horizon_std_floor_px=3.0):
        self.config = config
        self.horizon_std_floor_px = horizon_std_floor_px
        # Frame to frame, the widths of whole objects for when they are cut off.
        self.memory = WidthMemory() if remember_widths else None
        self.correlation_s = correlation_s
        self.enabled = enabled
        # Estimated (not calibrated) when the posterior sigma is below this share of the
        # calibration's spread.
        self.estimated_share = estimated_share
        self.offset_px = 0.0
        self.variance_px2 = None   # None: no state yet (the calibrated prior)
        self.last_stamp_s = None

    def reset(self):
        self.offset_px, self.variance_px2, self.last_stamp_s = 0.0, None, None
        if self.memory is not None:
            self.memory.reset()

    def range_frame(self, camera, boxes, class_names, stamp_s=None):
        """(RangingResult, PitchEstimate) of one frame."""
        widths = (None, None, np.full(len(class_names), -1))
        if self.memory is not None and self.config.method == 'fused':
            widths = self.memory.lookup(boxes, class_names, stamp_s)
        result, pitch = self._range_frame(camera, boxes, class_names, stamp_s, *widths[:2])
        if self.memory is not None:
            self.memory.update(camera, boxes, class_names, result, widths[2], stamp_s)
        return result, pitch

    def _range_frame(self, camera, boxes, class_names, stamp_s, width_m, width_std_m):
        prior_std = camera.focal_y * self.config.road_grade_std_rad
        own = {'width_m': width_m, 'width_std_m': width_std_m}
        if not self.enabled or self.config.method != 'fused':
            result = range_boxes(camera, boxes, class_names, self.config, **own)
            return result, PitchEstimate(camera.mount.pitch_rad,
                                         self.config.road_grade_std_rad, PITCH_CALIBRATED,
                                         0.0, 0)
        mean, var = self._predict(stamp_s, prior_std)
        first = range_boxes(camera, boxes, class_names, self.config, **own)
        delta, delta_var = self._evidence(camera, boxes, first)
        info_prior = 1.0 / var
        w = np.where(np.isfinite(delta), 1.0 / delta_var, 0.0)
        d = np.nan_to_num(delta)
        robust = np.ones_like(w)
        estimate = mean
        for _ in range(6):
            total = info_prior + (w * robust).sum()
            estimate = (info_prior * mean + (w * robust * d).sum()) / total
            r = (d - estimate) * np.sqrt(w)
            robust = 1.0 / (1.0 + (r / self.config.robust_scale) ** 2)
        wr = w * robust
        total = info_prior + wr.sum()
        # Leave-one-out: object i gets the horizon of the prior and the others.
        loo_total = total - wr
        loo = (info_prior * mean + (wr * d).sum() - wr * d) / loo_total
        # The estimate's own sigma is optimistic: the same cars, with the same height
        # errors, inform it frame after frame. Never surer than horizon_std_floor_px.
        loo_std = np.maximum(1.0 / np.sqrt(loo_total), self.horizon_std_floor_px)
        result = range_boxes(camera, boxes, class_names, self.config,
                             horizon_offset_px=loo, horizon_std_px=loo_std, **own)
        self.offset_px, self.variance_px2 = float(estimate), float(1.0 / total)
        std = np.sqrt(self.variance_px2)
        source = PITCH_ESTIMATED if std < self.estimated_share * prior_std else \
            PITCH_CALIBRATED
        # Rows lower than calibrated: the camera looks up (pitch, positive down, smaller).
        pitch = camera.mount.pitch_rad - np.arctan(self.offset_px / camera.focal_y)
        return result, PitchEstimate(float(pitch), float(std / camera.focal_y), source,
                                     self.offset_px, int((wr > 0).sum()))

    def _predict(self, stamp_s, prior_std):
        """The prior of this frame's offset: the last estimate, relaxed toward 0."""
        if self.variance_px2 is None:
            self.last_stamp_s = stamp_s
            return 0.0, prior_std ** 2
        dt = 0.1 if stamp_s is None or self.last_stamp_s is None else \
            max(stamp_s - self.last_stamp_s, 0.0)
        if stamp_s is not None:
            self.last_stamp_s = stamp_s
        a = np.exp(-dt / self.correlation_s)
        return a * self.offset_px, a * a * self.variance_px2 + (1 - a * a) * prior_std ** 2

    def _evidence(self, camera, boxes, result):
        """Per box, horizon offset (rows) and its variance; NaN where it says nothing."""
        boxes = np.asarray(boxes, float).reshape(-1, 4)
        n = len(boxes)
        delta = np.full(n, np.nan)
        var = np.full(n, np.nan)
        usable = (result.status == STATUS_OK) & np.isfinite(result.height_depth_m) \
            & np.isfinite(result.road_depth_m)
        if not usable.any():
            return delta, var
        x1, y1, x2, _ = boxes[usable].T
        y2 = result.contact_row_px[usable]
        bottom = np.column_stack([(x1 + x2) / 2, y2])
        per_row = np.abs(np.log(camera.road_depth(bottom + [0.0, 1.0]))
                         - np.log(result.road_depth_m[usable]))
        priors = [self.config.class_priors.get(name, GENERIC_PRIOR)
                  for name in np.asarray(result.class_used, dtype=object)[usable]]
        rel = np.array([p.height_std_m / p.height_m for p in priors])
        height_s = np.hypot(rel, np.sqrt(2) * self.config.box_edge_std_px / (y2 - y1))
        # d = f h / (v - v_horizon): 1 / per_row is the contact's rows below the horizon,
        # and the row where the road is at d_h lies (1 - d_road / d_h) / per_row above it.
        delta[usable] = (1.0 - result.road_depth_m[usable] / result.height_depth_m[usable]) \
            / per_row
        var[usable] = (height_s / per_row) ** 2 + self.config.row_std_px ** 2
        return delta, var
