# SPDX-License-Identifier: Apache-2.0
"""Detector speed on real KITTI frames: per-stage ms per frame, and the node's frame rate.

safedrive-detect-bench [--frames N] [--threads T] [--out out/]
prints a table (median and p95 of preprocessing, inference, postprocessing and their sum)
for fp32 and INT8 at 640x192, 832x256, 1248x384 and the default 640x192 + horizon band,
timed interleaved (one frame of each configuration in turn, so load changes hit all
alike), then feeds the safedrive-detect node (its defaults) back-to-back over DDS (next
frame as soon as the detections of the previous one arrive) and prints its frames per
second. The table is also written to OUT/detect_benchmark.txt.
"""
import argparse
import os
from pathlib import Path
import sys
import time

import numpy as np
from safedrive_common.machine import cpu_description

REPO_ROOT = Path(__file__).resolve().parents[3]
DRIVE = Path('raw') / '2011_09_26' / '2011_09_26_drive_0052_sync' / 'image_02' / 'data'
# (label, DetectorConfig overrides); the band rows use the defaults' band.
CONFIGS = [(f'{w}x{h} {p}', {'input_width': w, 'input_height': h, 'precision': p,
                             'band_height_px': 0})
           for w, h in ((640, 192), (832, 256), (1248, 384)) for p in ('fp32', 'int8')]
CONFIGS += [(f'640x192+band {p}', {'precision': p}) for p in ('fp32', 'int8')]
STAGES = ('preprocess', 'inference', 'postprocess', 'total')


def load_frames(kitti_dir, count):
    import cv2
    paths = sorted((Path(kitti_dir) / DRIVE).glob('*.png'))[:count]
    if not paths:
        raise FileNotFoundError(f'{Path(kitti_dir) / DRIVE}: no .png frames')
    return [np.ascontiguousarray(cv2.imread(str(p))[..., ::-1]) for p in paths]


def time_detectors(frames, threads, repeats, warmup=5):
    """{label: {stage: (median, p95)}} of every CONFIGS entry, timed interleaved."""
    from safedrive_detect.detector import Detector, DetectorConfig
    detectors = {label: Detector(DetectorConfig(threads=threads, **overrides))
                 for label, overrides in CONFIGS}
    for detector in detectors.values():
        for rgb in frames[:warmup]:
            detector.detect(rgb)
    samples = {label: {stage: [] for stage in STAGES} for label in detectors}
    for i in range(repeats):
        for label, detector in detectors.items():
            detector.detect(frames[i % len(frames)])
            timings = detector.last_timings_ms
            for stage in STAGES[:-1]:
                samples[label][stage].append(timings[stage])
            samples[label]['total'].append(sum(timings.values()))
    return {label: {stage: (float(np.median(v)), float(np.percentile(v, 95)))
                    for stage, v in stages.items()} for label, stages in samples.items()}


def time_node(frames, threads, repeats, timeout_s=120.0):
    """Frames per second and latency of safedrive-detect fed one frame after the other."""
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from safedrive_common.image import array_to_image
    from safedrive_common.qos import IMAGE_PUBLISHER_QOS, RESULT_QOS
    from safedrive_common.stamps import ns_to_stamp, stamp_to_ns
    from safedrive_common.testing import ManagedProcess, venv_script
    from safedrive_msgs.msg import Detection2DArray
    from sensor_msgs.msg import Image

    messages = [array_to_image(rgb, 'rgb8') for rgb in frames]
    args = [venv_script('safedrive-detect'), '--ros-args', '-p', f'threads:={threads}']
    with ManagedProcess(args, name='detect') as process:
        process.wait_for_line('ready:', timeout=timeout_s)
        context = Context()
        rclpy.init(context=context)
        node = rclpy.create_node('detect_bench_feeder', context=context)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        publisher = node.create_publisher(Image, 'camera/image_raw', IMAGE_PUBLISHER_QOS)
        received = {}
        node.create_subscription(Detection2DArray, 'detections', lambda m: received.setdefault(
            stamp_to_ns(m.header.stamp), time.perf_counter()), RESULT_QOS)
        try:
            deadline = time.monotonic() + timeout_s
            while publisher.get_subscription_count() == 0 or node.count_publishers(
                    'detections') == 0:
                executor.spin_once(timeout_sec=0.05)
                if time.monotonic() > deadline:
                    raise TimeoutError('safedrive-detect never connected')
            latencies, started, answered = [], None, 0
            for i in range(repeats + 3):
                msg = messages[i % len(messages)]
                ns_to_stamp(i + 1, msg.header.stamp)
                sent = time.perf_counter()
                if i == 3:  # the first frames warm the node up
                    started = sent
                publisher.publish(msg)
                # Best-effort input: resend if the frame got lost on the way.
                while i + 1 not in received:
                    executor.spin_once(timeout_sec=0.01)
                    if time.perf_counter() - sent > 5.0:
                        publisher.publish(msg)
                        sent = time.perf_counter()
                if i >= 3:
                    latencies.append(1e3 * (received[i + 1] - sent))
                    answered += 1
            elapsed = time.perf_counter() - started
        finally:
            executor.shutdown()
            node.destroy_node()
            rclpy.shutdown(context=context)
    return answered / elapsed, float(np.median(latencies)), float(np.percentile(latencies, 95))


def main(argv=None):
    from safedrive_common.env import configure_process_environment, pick_domain_id
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--kitti', default=str(REPO_ROOT.parent / 'shared' / 'kitti'))
    parser.add_argument('--frames', type=int, default=100, help='timed frames per size')
    parser.add_argument('--threads', type=int, default=1, help='onnxruntime threads')
    parser.add_argument('--out', default=str(REPO_ROOT / 'out'))
    parser.add_argument('--skip-node', action='store_true', help='only time the core')
    args = parser.parse_args(argv)
    configure_process_environment()
    os.environ.setdefault('ROS_DOMAIN_ID', str(pick_domain_id()))  # no cross-talk

    frames = load_frames(args.kitti, 78)
    lines = [f'safedrive_detect benchmark: YOLOv4-tiny, drive 0052 frames (1242x375), '
             f'{args.frames} frames per configuration (interleaved), {args.threads} '
             f'onnxruntime threads; {cpu_description()} at start',
             f'{"input":<20}' + ''.join(f'{s + " med":>16}{"p95":>8}' for s in STAGES)
             + '   [ms per frame]']
    print(lines[0], '\n' + lines[1], flush=True)
    for label, stats in time_detectors(frames, args.threads, args.frames).items():
        row = f'{label:<20}' + ''.join(f'{stats[s][0]:>16.1f}{stats[s][1]:>8.1f}'
                                       for s in STAGES)
        lines.append(row)
        print(row, flush=True)
    if not args.skip_node:
        fps, median, p95 = time_node(frames, args.threads, args.frames)
        lines.append(f'node safedrive-detect (its defaults), fed back-to-back over DDS: '
                     f'{fps:.1f} frames/s; image publish -> detections received '
                     f'median {median:.1f} ms, p95 {p95:.1f} ms')
        print(lines[-1], flush=True)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / 'detect_benchmark.txt').write_text('\n'.join(lines) + '\n')
    print(f'wrote {out / "detect_benchmark.txt"}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
