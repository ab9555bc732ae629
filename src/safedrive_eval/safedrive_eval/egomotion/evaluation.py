# SPDX-License-Identifier: Apache-2.0
"""Visual ego speed against a reference speed, frame by frame (no ROS).

Sources (each yields Frame records in time order):
- a KITTI raw drive folder with oxts: the reference is oxts vf (field 8); an image pair
  measures the mean speed over its interval, so it is compared with the mean vf of the
  two frames;
- a rosbag2 bag with camera/image_raw(/compressed), camera/camera_info and
  /vehicle/twist (the sample bag of drive 0052 carries the lidar-odometry speed there;
  its twist at frame k is the scan pair (k - 1, k), the same interval as the image pair).
"""
from dataclasses import dataclass, field
import math
from pathlib import Path
import time

import numpy as np

from safedrive_egomotion.egomotion import camera_matrix, EgoMotionEstimator

NOMINAL_PERIOD_S = 0.1035   # KITTI raw camera period, for drives without timestamps.txt


@dataclass
class Frame:
    stamp_s: float
    rgb: np.ndarray
    P: np.ndarray
    reference_mps: float        # forward speed over the interval ending here (NaN: none)


@dataclass
class FrameResult:
    stamp_s: float
    reference_mps: float
    estimate: object            # EgoMotionEstimate
    cpu_ms: float


@dataclass
class Evaluation:
    name: str
    results: list = field(default_factory=list)

    def arrays(self):
        pairs = self.results[1:]     # the first frame has no previous image
        ref = np.array([r.reference_mps for r in pairs])
        est = np.array([r.estimate.speed_mps if r.estimate.valid else np.nan for r in pairs])
        still = np.array([r.estimate.valid and r.estimate.standstill for r in pairs])
        valid = np.array([r.estimate.valid for r in pairs])
        cpu = np.array([r.cpu_ms for r in pairs])
        return ref, est, still, valid, cpu


def kitti_raw_frames(drive_dir, limit=None):
    """Frames of a KITTI raw drive folder, the reference from oxts vf when it has oxts."""
    from safedrive_bag_tools import kitti_raw
    from safedrive_common.kitti import read_raw_camera_calibration

    layout = kitti_raw.find_drive(drive_dir)
    calibration = read_raw_camera_calibration(layout.calib_cam_to_cam)
    frames = layout.frames[:limit] if limit else layout.frames
    if layout.image_timestamps is not None:
        stamps = np.array(kitti_raw.read_timestamps(layout.image_timestamps, frames)) * 1e-9
    else:
        stamps = np.array(frames, float) * NOMINAL_PERIOD_S
    vf = np.full(len(frames), np.nan)
    if layout.oxts_dir is not None:
        vf = np.array([kitti_raw.read_oxts(layout.oxts_path(f))['vf'] for f in frames])
    for i, frame in enumerate(frames):
        _, rgb = kitti_raw.read_png_rgb(layout.image_path(frame), calibration.width,
                                        calibration.height)
        reference = (vf[i] + vf[i - 1]) / 2 if i else vf[0]
        yield Frame(float(stamps[i]), rgb, calibration.P_rect, float(reference))


def bag_frames(path, image_topic='/camera/image_raw', info_topic='/camera/camera_info',
               twist_topic='/vehicle/twist'):
    """Frames of a bag; the reference is the twist of the image's stamp (NaN if none)."""
    import cv2
    from rosbags.highlevel import AnyReader
    from safedrive_common.bag_types import typestore
    from safedrive_common.image import image_to_rgb
    from safedrive_common.stamps import stamp_to_ns

    with AnyReader([Path(path)], default_typestore=typestore()) as reader:
        by_topic = {c.topic: c for c in reader.connections}
        if image_topic not in by_topic and f'{image_topic}/compressed' in by_topic:
            image_topic = f'{image_topic}/compressed'
        for topic in (image_topic, info_topic):
            if topic not in by_topic:
                raise ValueError(f'{path}: no topic {topic}; the bag has '
                                 f'{", ".join(sorted(by_topic))}')
        infos, twists = {}, {}
        small = [by_topic[info_topic]] + ([by_topic[twist_topic]] if twist_topic in by_topic
                                          else [])
        for connection, _, raw in reader.messages(connections=small):
            msg = reader.deserialize(raw, connection.msgtype)
            if connection.topic == info_topic:
                infos[stamp_to_ns(msg.header.stamp)] = msg
            else:
                twists[stamp_to_ns(msg.header.stamp)] = msg.twist.linear.x
        if not infos:
            raise ValueError(f'{path}: {info_topic} has no messages')
        any_info = next(iter(infos.values()))
        for connection, _, raw in reader.messages(connections=[by_topic[image_topic]]):
            msg = reader.deserialize(raw, connection.msgtype)
            stamp = stamp_to_ns(msg.header.stamp)
            if connection.msgtype.endswith('CompressedImage'):
                bgr = cv2.imdecode(np.asarray(msg.data, np.uint8), cv2.IMREAD_COLOR)
                if bgr is None:
                    raise ValueError(f'{path}: {image_topic} at {stamp} ns does not decode')
                rgb = bgr[..., ::-1]
            else:
                rgb = image_to_rgb(msg)
            P = np.asarray(infos.get(stamp, any_info).p, float).reshape(3, 4)
            yield Frame(stamp * 1e-9, np.ascontiguousarray(rgb), P,
                        float(twists.get(stamp, math.nan)))


def evaluate(name, frames, config, detector=None):
    """Run the estimator over `frames`; detector(rgb) -> boxes masks the older image."""
    evaluation = Evaluation(name)
    estimator, boxes = None, None
    for frame in frames:
        if estimator is None:
            estimator = EgoMotionEstimator(camera_matrix(frame.P), frame.rgb.shape[1::-1],
                                           config)
        start = time.process_time()
        estimate = estimator.update(frame.rgb, frame.stamp_s, boxes)
        cpu_ms = (time.process_time() - start) * 1e3
        # Detections of this image mask it when it is the older one (as in the graph).
        boxes = detector(frame.rgb) if detector is not None else None
        evaluation.results.append(FrameResult(frame.stamp_s, frame.reference_mps, estimate,
                                              cpu_ms))
    if estimator is None:
        raise ValueError(f'{name}: no frames')
    return evaluation


@dataclass
class Summary:
    name: str
    pairs: int
    valid: int
    mean_reference_mps: float
    mean_abs_error_mps: float       # over valid pairs with a reference
    max_abs_error_mps: float
    percent_of_reference: float     # mean abs error / mean |reference|
    stopped_reference: int          # pairs the reference calls stopped
    stopped_detected: int           # ... of which the estimate says standstill
    false_standstill: int           # standstill while the reference moves
    cpu_ms_mean: float
    cpu_ms_median: float
    cpu_ms_p95: float


def summarise(evaluation, stopped_below_mps=0.2):
    """Summary; the reference calls the car stopped below `stopped_below_mps`."""
    ref, est, still, valid, cpu = evaluation.arrays()
    scored = valid & np.isfinite(ref)
    error = np.abs(est[scored] - ref[scored])
    stopped = np.isfinite(ref) & (np.abs(ref) < stopped_below_mps)
    mean_ref = float(np.mean(np.abs(ref[np.isfinite(ref)]))) if np.isfinite(ref).any() \
        else math.nan
    mae = float(error.mean()) if error.size else math.nan
    return Summary(
        name=evaluation.name, pairs=len(ref), valid=int(valid.sum()),
        mean_reference_mps=mean_ref, mean_abs_error_mps=mae,
        max_abs_error_mps=float(error.max()) if error.size else math.nan,
        percent_of_reference=100 * mae / mean_ref if mean_ref > 0 else math.nan,
        stopped_reference=int(stopped.sum()), stopped_detected=int((stopped & still).sum()),
        false_standstill=int((~stopped & np.isfinite(ref) & still).sum()),
        cpu_ms_mean=float(cpu.mean()) if cpu.size else math.nan,
        cpu_ms_median=float(np.median(cpu)) if cpu.size else math.nan,
        cpu_ms_p95=float(np.percentile(cpu, 95)) if cpu.size else math.nan)


def format_table(summaries):
    lines = ['| data | pairs | valid | mean ref speed m/s | mean abs error m/s | % of ref | '
             'max abs error m/s | ref stopped: standstill detected | false standstill | '
             'CPU ms/frame mean / median / p95 |', '|---|---|---|---|---|---|---|---|---|---|']
    for s in summaries:
        lines.append(
            f'| {s.name} | {s.pairs} | {s.valid} | {s.mean_reference_mps:.2f} | '
            f'{s.mean_abs_error_mps:.3f} | {s.percent_of_reference:.1f} | '
            f'{s.max_abs_error_mps:.3f} | {s.stopped_detected} of {s.stopped_reference} | '
            f'{s.false_standstill} | {s.cpu_ms_mean:.1f} / {s.cpu_ms_median:.1f} / '
            f'{s.cpu_ms_p95:.1f} |')
    return '\n'.join(lines)


def plot(evaluations, path):
    """Speed over time per evaluation (one panel each) into a PNG."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(len(evaluations), 1, figsize=(8, 3.2 * len(evaluations)),
                                squeeze=False)
    for axis, evaluation in zip(axes[:, 0], evaluations):
        t0 = evaluation.results[0].stamp_s
        time_s = np.array([r.stamp_s - t0 for r in evaluation.results[1:]])
        ref, est, still, valid, _ = evaluation.arrays()
        axis.plot(time_s, ref, 'k.-', label='reference')
        axis.plot(time_s, est, 'C0o-', ms=3, label='camera (this package)')
        if still.any():
            axis.plot(time_s[still], est[still], 'C2s', ms=5, label='standstill')
        if (~valid).any():
            axis.plot(time_s[~valid], np.zeros((~valid).sum()), 'rx', label='invalid')
        axis.set_title(evaluation.name, fontsize=9)
        axis.set_xlabel('time [s]')
        axis.set_ylabel('forward speed [m/s]')
        axis.grid(alpha=0.3)
        axis.legend(fontsize=8)
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)
