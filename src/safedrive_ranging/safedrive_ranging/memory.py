# SPDX-License-Identifier: Apache-2.0
"""The width an object showed while it was whole, for the frames in which it is cut off.

A car we close in on loses its road contact below the image (stop-and-go); its height cue
goes with it, and the class's width prior is off by the car's own width (a Passat is 8 %
wider than the mean car: +0.25 m at 3 m). While its box was whole and near the optical
axis (rear view: box width = the car's width), its metric width was measured at the fused
depth. Boxes are followed from frame to frame by overlap (IoU >= 0.3, same class family,
at most `max_gap_s` apart); a bottom-cut box that continues a remembered one is ranged
with the remembered width instead of the class prior.
"""
import numpy as np

from safedrive_ranging.evaluation import CLASS_FAMILIES, iou
from safedrive_ranging.ranging import STATUS_OK

MIN_IOU = 0.3
MAX_TAN_BEARING = 0.1   # rear view: the box width is the object's width


class WidthMemory:
    def __init__(self, max_gap_s=0.5):
        self.max_gap_s = max_gap_s
        self.reset()

    def reset(self):
        self.boxes = np.zeros((0, 4))
        self.families = []
        self.width_m = np.zeros(0)
        self.width_std_m = np.zeros(0)
        self.stamp_s = None

    def lookup(self, boxes, class_names, stamp_s=None):
        """(width, std) per box continuing a remembered one (NaN where none); also the
        index of the remembered box each continues (-1)."""
        boxes = np.asarray(boxes, float).reshape(-1, 4)
        n = len(boxes)
        width, std, source = np.full(n, np.nan), np.full(n, np.nan), np.full(n, -1)
        stale = stamp_s is not None and self.stamp_s is not None \
            and not 0 <= stamp_s - self.stamp_s <= self.max_gap_s
        if stale or not len(self.boxes):
            return width, std, source
        taken = set()
        for i in np.argsort(-(boxes[:, 3] - boxes[:, 1])):  # big (near) boxes first
            if not np.all(np.isfinite(boxes[i])):
                continue
            overlaps = iou(boxes[i], self.boxes)
            family = CLASS_FAMILIES.get(class_names[i], class_names[i])
            for j in np.argsort(-overlaps):
                if overlaps[j] < MIN_IOU:
                    break
                if j not in taken and self.families[j] == family:
                    taken.add(j)
                    width[i], std[i], source[i] = self.width_m[j], self.width_std_m[j], j
                    break
        return width, std, source

    def update(self, camera, boxes, class_names, result, source, stamp_s=None):
        """Remember this frame's boxes with their width: a new measurement where the box is
        whole and seen from behind, fused with what its predecessor had."""
        boxes = np.asarray(boxes, float).reshape(-1, 4)
        fx, cx = camera.K[0, 0], camera.K[0, 2]
        x1, x2 = boxes[:, 0], boxes[:, 2]
        straddles = (x1 - cx) * (x2 - cx) < 0
        tan_bearing = np.where(straddles, 0.0,
                               np.minimum(np.abs(x1 - cx), np.abs(x2 - cx)) / fx)
        whole = (result.status == STATUS_OK) & (tan_bearing < MAX_TAN_BEARING) \
            & np.isfinite(result.depth_m)
        with np.errstate(invalid='ignore'):
            measured = (x2 - x1) * result.depth_m / fx
            measured_std = np.hypot(result.longitudinal_std_m / result.depth_m * measured,
                                    2.0 * result.depth_m / fx)
        width, std = np.full(len(boxes), np.nan), np.full(len(boxes), np.nan)
        for i in range(len(boxes)):
            j = source[i]
            old = (self.width_m[j], self.width_std_m[j]) if j >= 0 else (np.nan, np.nan)
            if whole[i] and np.isfinite(measured[i]):
                if np.isfinite(old[0]):
                    w_old, w_new = 1 / old[1] ** 2, 1 / measured_std[i] ** 2
                    width[i] = (w_old * old[0] + w_new * measured[i]) / (w_old + w_new)
                    # Never surer than a few measurements: errors of one car repeat.
                    std[i] = max(1 / np.sqrt(w_old + w_new), 0.5 * measured_std[i], 0.03)
                else:
                    width[i], std[i] = measured[i], measured_std[i]
            else:
                width[i], std[i] = old
        keep = np.all(np.isfinite(boxes), axis=1)
        self.boxes = boxes[keep]
        self.families = [CLASS_FAMILIES.get(c, c) for c, k in zip(class_names, keep) if k]
        self.width_m, self.width_std_m = width[keep], std[keep]
        self.stamp_s = stamp_s
