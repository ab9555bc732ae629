# SPDX-License-Identifier: Apache-2.0
"""Class size priors of the size cues, and how they were fitted.

The size cues compare a box's pixel size with what an object of its class spans at a
camera depth d: box height h_px = fy * H / d, box width w_px = fx * W(t) / d. H and W are
*effective* sizes (what the tight 2D box of a real object spans), not the 3D box's: a car's
2D box reaches from its nearest bottom corner to the top of its roof, and from a bearing
t = tan(angle off the optical axis) its box also holds the visible side, so
W(t) = width_m + width_slope_m * t, its spread width_std_m + width_std_slope_m * t.

Fitted by `fit_priors` on the label boxes of the EVEN KITTI tracking sequences
(0000, 0002, 0004, 0006, 0008, 0010) only; the README reports the odd ones (held out) and
all of them. Robust statistics (median, 1.4826 MAD), whole objects only (not truncated, not
cut off, occlusion <= 1, camera depth > 3 m); spreads have a physical floor (4 % height,
5 % width: the variety of real vehicles, more than a few sequences show). Refit:
    python -m safedrive_ranging.priors ../shared/kitti/tracking/training 0000 0002 ...
Classes the fit split holds too few of (Tram, Person_sitting) take the KITTI object
training set's published means with a spread doubled for the small sample.
"""
from dataclasses import dataclass
import sys

import numpy as np


@dataclass(frozen=True)
class ClassPrior:
    """Typical effective size of one class (metres), see the module docstring."""

    height_m: float
    height_std_m: float
    width_m: float
    width_std_m: float = 0.2
    width_slope_m: float = 0.0       # effective width grows by this per unit tan(bearing)
    width_std_slope_m: float = 0.0
    length_m: float = 4.0            # 3D length (KITTI label means, even sequences)
    # How far the lowest visible point (wheels' contact) lies behind the near face, for
    # boxes that end there (detectors): a car's overhang, about (length - wheelbase) / 2
    # (3.9 m cars on a 2.6 m wheelbase: 0.65 m) plus the tyre's own radius to its contact.
    overhang_m: float = 0.0

    def width_at(self, tan_bearing):
        return self.width_m + self.width_slope_m * tan_bearing

    def width_std_at(self, tan_bearing):
        return self.width_std_m + self.width_std_slope_m * tan_bearing


# Car, Van, Pedestrian heights and the Car width model: fit_priors on the even sequences
# (rounded). The rest physical, because the fit split holds only a handful of distinct
# objects of them (each track repeats one object over many frames, and the two halves
# disagree by more than the fitted spread): trucks 2.5-2.6 m wide plus mirrors, 8-12 m
# long; a person's width 0.45 m at the shoulders plus the stride; a bicycle 1.7 m long, so
# a cyclist's width swings with its heading; trams as published for KITTI.
CLASS_PRIORS = {
    'Car': ClassPrior(1.53, 0.15, 1.68, 0.12, 3.98, 1.47, 3.9, 0.7),
    'Van': ClassPrior(2.08, 0.27, 1.91, 0.30, 4.90, 1.50, 4.7, 0.8),
    'Truck': ClassPrior(3.35, 0.33, 2.90, 0.35, 7.00, 3.00, 10.2, 1.0),
    'Tram': ClassPrior(3.53, 0.34, 2.54, 0.35, 10.0, 5.00, 16.0, 1.5),
    'Pedestrian': ClassPrior(1.73, 0.08, 0.55, 0.15, 0.30, 0.30, 0.6),
    'Person_sitting': ClassPrior(1.27, 0.28, 0.59, 0.20, 0.30, 0.30, 0.8),
    'Cyclist': ClassPrior(1.72, 0.09, 1.00, 0.45, 1.20, 1.00, 1.7),
    'Misc': ClassPrior(1.90, 0.55, 1.40, 0.50, 2.00, 1.00, 2.2, 0.3),
}
# A class ranging does not know: a road user of some size; the cues' spreads are so wide
# that the road contact decides where it has one.
GENERIC_PRIOR = ClassPrior(1.70, 0.70, 1.50, 0.80, 2.00, 1.50, 3.0, 0.3)

MIN_HEIGHT_SPREAD = 0.04
MIN_WIDTH_SPREAD = 0.05


def fit_priors(columns, focal_px, center_x_px, min_count=60):
    """{class: ClassPrior} from label rows (tracking_eval columns) of whole objects."""
    depth = columns['truth_longitudinal_m'] + columns.get('camera_to_bumper_m', 1.65)
    x1, y1, x2, y2 = (columns[k] for k in ('x1', 'y1', 'x2', 'y2'))
    whole = ((columns['truncated'] == 0) & (columns['occluded'] <= 1) & (depth > 3)
             & (y2 < y2.max() - 15) & (x1 > 3) & (x2 < x2.max() - 3))
    inner = np.where((x1 - center_x_px) * (x2 - center_x_px) < 0, 0.0,
                     np.minimum(np.abs(x1 - center_x_px), np.abs(x2 - center_x_px)))
    tan_bearing = inner / focal_px
    height = (y2 - y1) * depth / focal_px
    width = (x2 - x1) * depth / focal_px
    priors = {}
    for name in sorted(set(columns['class_name'])):
        m = whole & (columns['class_name'] == name)
        if m.sum() < min_count:
            continue
        h_med = float(np.median(height[m]))
        h_std = max(_mad_std(height[m]), MIN_HEIGHT_SPREAD * h_med)
        t = tan_bearing[m]
        A = np.column_stack([np.ones(m.sum()), t])
        coef = _robust_line(A, width[m])
        residual = np.abs(width[m] - A @ coef) * 1.4826
        spread = _robust_line(A, residual)
        w0 = float(coef[0])
        priors[name] = ClassPrior(h_med, h_std, w0, max(float(spread[0]), MIN_WIDTH_SPREAD * w0),
                                  float(coef[1]), max(float(spread[1]), 0.0))
    return priors


def _mad_std(values):
    return float(1.4826 * np.median(np.abs(values - np.median(values))))


def _robust_line(A, y, iterations=10):
    """Least absolute deviations by iterated reweighting (the median's line)."""
    coef = np.linalg.lstsq(A, y, rcond=None)[0]
    for _ in range(iterations):
        w = 1.0 / np.maximum(np.abs(y - A @ coef), 1e-3)
        coef = np.linalg.lstsq(A * w[:, None] ** 0.5, y * w ** 0.5, rcond=None)[0]
    return coef


def main(argv=None):
    from safedrive_common.kitti import tracking_sequences
    from safedrive_ranging import tracking_eval
    from safedrive_ranging.settings import from_values, load_params_file

    argv = sys.argv[1:] if argv is None else argv
    folder, names = argv[0], argv[1:] or None
    mount, config = from_values(load_params_file())
    sequences = tracking_sequences(folder, names)
    columns = tracking_eval.concatenate(
        [tracking_eval.range_sequence(s, mount, config) for s in sequences])
    P2 = sequences[0].calibration.P2
    for name, prior in fit_priors(columns, P2[0, 0], P2[0, 2]).items():
        print(f"    '{name}': ClassPrior({prior.height_m:.2f}, {prior.height_std_m:.2f}, "
              f'{prior.width_m:.2f}, {prior.width_std_m:.2f}, {prior.width_slope_m:.2f}, '
              f'{prior.width_std_slope_m:.2f}),')
    return 0


if __name__ == '__main__':
    sys.exit(main())
