# SPDX-License-Identifier: Apache-2.0
"""safedrive-bag-bench: the bag tools' figures, measured on the real KITTI drives.

- conversion speed (frames/s) and bag size of drive 0052: raw rgb8 vs JPEG, with and
  without lidar ego speed;
- lidar ego speed against oxts vf on drive 0002;
- player timing (lateness median / p99 / max) at a rate, into a recorder process.

Prints a markdown report and writes it to OUT/bag_tools_bench.md. Run it on an idle
machine: the timings depend on the load.
"""
import argparse
from pathlib import Path
import signal
import subprocess
import sys
import tempfile

import numpy as np
from safedrive_bag_tools import kitti_raw
from safedrive_bag_tools.kitti2bag import ConversionOptions, convert_drive
from safedrive_bag_tools.lidar_odometry import ego_motion

DAY = Path('raw') / '2011_09_26'
IMAGE_TOPIC = '/camera/image_raw'   # what the player publishes (raw, or decompressed)
CONVERSIONS = [
    # (name, options)
    ('raw rgb8, constant speed', dict(ego_speed_mps=0.0)),
    ('JPEG q90, constant speed', dict(compress='jpeg', ego_speed_mps=0.0)),
    ('JPEG q90, lidar ego speed (the sample bag)', dict(compress='jpeg',
                                                        ego_speed_from='lidar')),
]


def folder_size_mb(folder):
    return sum(p.stat().st_size for p in Path(folder).iterdir()) / 1e6


def bench_conversions(kitti, work):
    drive = kitti / DAY / '2011_09_26_drive_0052_sync'
    rows, bags = [], {}
    for index, (name, options) in enumerate(CONVERSIONS):
        bag = work / f'drive_0052_{index}'
        report = convert_drive(drive, bag, ConversionOptions(progress=False, **options))
        rows.append(f'| {name} | {report.frames} | {report.seconds:.1f} | '
                    f'{report.frames_per_second:.1f} | {folder_size_mb(bag):.1f} |')
        bags[name] = bag
    table = ['| drive 0052 conversion | frames | s | frames/s | MB |', '|---|---|---|---|---|']
    return table + rows, bags


def bench_lidar_speed(kitti):
    drive = kitti / DAY / '2011_09_26_drive_0002_sync'
    frames = list(range(10))
    stamps = kitti_raw.read_timestamps(drive / 'velodyne_points' / 'timestamps.txt', frames)
    scans = [kitti_raw.read_velodyne(drive / 'velodyne_points' / 'data' / f'{f:010d}.bin')
             for f in frames]
    lidar = np.array([m.velocity_mps[0] for m in ego_motion(scans, [s * 1e-9 for s in stamps])])
    vf = np.array([kitti_raw.read_oxts(drive / 'oxts' / 'data' / f'{f:010d}.txt')['vf']
                   for f in frames])
    error = lidar - (vf[1:] + vf[:-1]) / 2   # a scan pair measures the interval's mean
    return [f'Lidar ego speed vs oxts vf, drive 0002 ({len(error)} scan pairs, vf '
            f'{vf.min():.2f}-{vf.max():.2f} m/s): mean error {error.mean():+.3f} m/s, mean '
            f'|error| {np.abs(error).mean():.3f} m/s, max |error| {np.abs(error).max():.3f} m/s']


def bench_player(bag, rate, decompress):
    """Play `bag` through the API into a safedrive-record process; the summary."""
    import rclpy
    from safedrive_bag_tools.player import BagPlayer, PlayOptions
    recorder_bin = Path(sys.executable).parent / 'safedrive-record'
    with tempfile.TemporaryDirectory() as folder:
        recorder = subprocess.Popen([str(recorder_bin), '-o', f'{folder}/rec', '--all',
                                     '--discovery-period', '0.2'],
                                    stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT)
        context = rclpy.Context()
        context.init()
        node = rclpy.create_node('bag_bench_player', context=context)
        try:
            player = BagPlayer(node, bag, PlayOptions(rate=rate, decompress=decompress,
                                                      wait_for_subscribers_s=20))
            summary = player.play()
            player.close()
        finally:
            node.destroy_node()
            context.try_shutdown()
            recorder.send_signal(signal.SIGINT)
            recorder.wait(30)
    return summary


def main(argv=None):
    parser = argparse.ArgumentParser(prog='safedrive-bag-bench', description=__doc__.split(
        '\n\n')[0])
    parser.add_argument('--kitti', default='../shared/kitti', help='the shared KITTI folder')
    parser.add_argument('--out', default='out', help='folder for bag_tools_bench.md')
    parser.add_argument('--rate', type=float, default=1.0, help='player rate (default 1)')
    args = parser.parse_args(argv)
    from safedrive_common.env import configure_process_environment
    configure_process_environment()
    kitti = Path(args.kitti).resolve()
    lines = ['# safedrive_bag_tools benchmark', '']
    with tempfile.TemporaryDirectory() as work:
        table, bags = bench_conversions(kitti, Path(work))
        lines += table + [''] + bench_lidar_speed(kitti) + ['']
        lines += [f'| player, rate {args.rate}, into a recorder | messages | lateness median '
                  'ms | p99 ms | max ms | images only: median ms | p99 ms |',
                  '|---|---|---|---|---|---|---|']
        for name, decompress in ((CONVERSIONS[0][0], False), (CONVERSIONS[2][0], True)):
            summary = bench_player(bags[name], args.rate, decompress)
            label = f'{name}{", --decompress" if decompress else ""}'
            lines.append(f'| {label} | {sum(summary.counts.values())} | '
                         f'{summary.lateness_percentile_ms(50):.2f} | '
                         f'{summary.lateness_percentile_ms(99):.2f} | '
                         f'{summary.lateness_percentile_ms(100):.2f} | '
                         f'{summary.lateness_percentile_ms(50, IMAGE_TOPIC):.2f} | '
                         f'{summary.lateness_percentile_ms(99, IMAGE_TOPIC):.2f} |')
    report = '\n'.join(lines) + '\n'
    print(report)
    Path(args.out).mkdir(parents=True, exist_ok=True)
    (Path(args.out) / 'bag_tools_bench.md').write_text(report)
    return 0


if __name__ == '__main__':
    sys.exit(main())
