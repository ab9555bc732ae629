# SPDX-License-Identifier: Apache-2.0
"""safedrive-bench-tracker: per-frame cost of the tracker core with many objects.

50 cars (default) spread over three lanes, each moving at its own relative velocity,
measured with the scenario noise model every frame at 10 Hz; the time of each
tracker.update call is measured after a warm-up. A printout, not a test.
"""
import argparse
from pathlib import Path
import sys
import time

import numpy as np

from safedrive_common.scenarios import Frame, measure_frame, NoiseModel, ObjectTruth
from safedrive_tracker.core import make_tracker, TrackerConfig


def traffic(objects, frames, rng):
    """Frames of `objects` cars, 8-60 m ahead in lanes at -3.5, 0, 3.5 m, 10 Hz."""
    start = np.column_stack([rng.uniform(8.0, 60.0, objects),
                             rng.choice([-3.5, 0.0, 3.5], objects) + rng.uniform(-1, 1, objects)])
    # Slow relative motion keeps all of them in view for the whole run.
    velocity = np.column_stack([rng.uniform(-0.5, 0.5, objects),
                                rng.uniform(-0.05, 0.05, objects)])
    result = []
    for index in range(frames):
        t = 0.1 * index
        position = start + velocity * t
        result.append(Frame(t, 15.0, [ObjectTruth(i + 1, 'Car', *position[i], *velocity[i])
                                      for i in range(objects)]))
    return result


def time_method(method, frames, noise, seed):
    rng = np.random.default_rng(seed)
    measurements = [measure_frame(frame, noise, rng) for frame in frames]
    tracker = make_tracker(TrackerConfig(method=method))
    costs = []
    for frame, frame_measurements in zip(frames, measurements):
        start = time.perf_counter()
        tracks = tracker.update(frame.t_s, frame_measurements, frame.ego_speed_mps)
        costs.append(time.perf_counter() - start)
    detections = np.mean([len(m) for m in measurements])
    return np.array(costs[20:]) * 1e3, len(tracks), detections


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--objects', type=int, default=50)
    parser.add_argument('--frames', type=int, default=200)
    parser.add_argument('--out', type=Path, default=None, help='also write the table here')
    args = parser.parse_args(argv)
    frames = traffic(args.objects, args.frames, np.random.default_rng(7))
    noise = NoiseModel(half_fov_deg=90.0)   # all objects in view: the cost is the point
    lines = [f'tracker.update per frame, {args.objects} objects, {args.frames} frames '
             '(first 20 skipped)',
             f'{"method":10s}  {"mean_ms":>8s}  {"median_ms":>9s}  {"p95_ms":>7s}  '
             f'{"max_ms":>7s}  detections/frame  tracks_at_end']
    for method in ('kalman', 'euclidean'):
        costs, tracks, detections = time_method(method, frames, noise, seed=8)
        lines.append(f'{method:10s}  {costs.mean():8.3f}  {np.median(costs):9.3f}  '
                     f'{np.percentile(costs, 95):7.3f}  {costs.max():7.3f}  '
                     f'{detections:16.1f}  {tracks}')
    print('\n'.join(lines))
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text('\n'.join(lines) + '\n')
    return 0


if __name__ == '__main__':
    sys.exit(main())
