# SPDX-License-Identifier: Apache-2.0
"""safedrive-haptics-bench: latency from a danger publish to the frame reaching the device.

Starts the emulator on a pty and the haptics node (min on-time 0, so every frame changes
the level), publishes danger frames whose level differs from the last one, and takes
t(emulator read the frame that changed the level) - t(publish), both CLOCK_MONOTONIC.
That covers DDS, the node's callback, the link thread's wake-up and the pty write/read.
Then floods danger at 100 Hz with a constant level and reports the heartbeat intervals
seen by the emulator (they should stay at 1/heartbeat_hz).
Prints the tables and writes them to <out>/haptics_latency.txt.
"""
import argparse
import os
from pathlib import Path
import statistics
import sys
import tempfile
import time

from safedrive_common.env import run_environment
from safedrive_common.testing import ManagedProcess, venv_script
from safedrive_haptics.emulator_process import EmulatorProcess

# D values and the pattern each should produce (Table 3); consecutive ones always differ.
STEPS = ((7.5, '1'), (8.5, '2'), (9.5, '3'), (0.0, '0'))
TARGET_MEDIAN_MS = 10.0


def percentile(values, fraction):
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(round(fraction * (len(ordered) - 1))))]


def measure(samples, period_s, workdir):
    import rclpy
    from safedrive_common.qos import DANGER_QOS
    from safedrive_msgs.msg import Danger

    link = Path(workdir) / 'haptics.pty'
    with EmulatorProcess(link, '--log-frames') as sim, ManagedProcess(
            [venv_script('safedrive-haptics'), '--ros-args', '-p', f'port:={link}',
             '-p', 'min_on_time_s:=[0.0, 0.0, 0.0]', '-p', 'watchdog_timeout_s:=1.0'],
            name='haptics') as node:
        node.wait_for_line('connected to', timeout=30.0)
        rclpy.init()
        ros = rclpy.create_node('haptics_bench')
        publisher = ros.create_publisher(Danger, 'danger', DANGER_QOS)
        try:
            deadline = time.monotonic() + 30.0
            while publisher.get_subscription_count() == 0 and time.monotonic() < deadline:
                time.sleep(0.05)
            for _ in range(10):                     # warm up: discovery, first frames
                publisher.publish(Danger(valid=True, max_danger=0.0))
                time.sleep(period_s)
            latencies, lost = [], 0
            for index in range(samples):
                danger, pattern = STEPS[index % len(STEPS)]
                mark = sim.mark()
                sent = time.monotonic()
                publisher.publish(Danger(valid=True, max_danger=danger, max_danger_track_id=1))
                try:
                    change = sim.events('level', mark, timeout=1.0,
                                        where=lambda f, p=pattern: f['new'] == p)[0]
                    latencies.append((float(change['t_mono']) - sent) * 1000.0)
                except TimeoutError:
                    lost += 1
                time.sleep(period_s)
            intervals = flood(publisher, Danger, sim)
        finally:
            ros.destroy_node()
            rclpy.shutdown()
    return latencies, lost, intervals


def flood(publisher, danger_type, sim, seconds=3.0, rate_hz=100.0):
    """Intervals [ms] between frames reaching the device while danger floods."""
    for _ in range(20):                         # settle on level 2 first
        publisher.publish(danger_type(valid=True, max_danger=8.5))
        time.sleep(1.0 / rate_hz)
    mark = sim.mark()
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        publisher.publish(danger_type(valid=True, max_danger=8.5))
        time.sleep(1.0 / rate_hz)
    times = [float(f['t_mono']) for f in sim.events('frame', mark)]
    return [(b - a) * 1000.0 for a, b in zip(times, times[1:])]


def table(latencies, lost):
    median = statistics.median(latencies)
    rows = [
        ('samples', f'{len(latencies)}'),
        ('lost (no level change within 1 s)', f'{lost}'),
        ('min [ms]', f'{min(latencies):.2f}'),
        ('median [ms]', f'{median:.2f}'),
        ('p95 [ms]', f'{percentile(latencies, 0.95):.2f}'),
        ('max [ms]', f'{max(latencies):.2f}'),
        (f'median < {TARGET_MEDIAN_MS:.0f} ms', 'yes' if median < TARGET_MEDIAN_MS else 'NO'),
    ]
    width = max(len(name) for name, _ in rows)
    lines = ['danger publish -> device read of the frame (emulator on a pty)',
             *(f'{name:<{width}}  {value:>8}' for name, value in rows)]
    return '\n'.join(lines)


def heartbeat_table(intervals):
    lines = ['heartbeat at the device while danger floods at 100 Hz (default 10 Hz)',
             f'frames                  {len(intervals) + 1:>8}',
             f'median interval [ms]    {statistics.median(intervals):>8.1f}',
             f'max interval [ms]       {max(intervals):>8.1f}',
             f'rate [Hz]               {1000.0 / statistics.mean(intervals):>8.1f}']
    return '\n'.join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--samples', type=int, default=200)
    parser.add_argument('--period', type=float, default=0.05, help='seconds between frames')
    parser.add_argument('--out', default='out', help='folder of haptics_latency.txt')
    args = parser.parse_args(argv)
    os.environ.update(run_environment())        # this process and its children: one domain
    with tempfile.TemporaryDirectory(prefix='haptics-bench-') as workdir:
        latencies, lost, intervals = measure(args.samples, args.period, workdir)
    if not latencies or len(intervals) < 2:
        print('no level change or heartbeat reached the emulator', file=sys.stderr)
        return 1
    text = table(latencies, lost) + '\n\n' + heartbeat_table(intervals)
    print(text)
    Path(args.out).mkdir(parents=True, exist_ok=True)
    (Path(args.out) / 'haptics_latency.txt').write_text(text + '\n')
    return 0


if __name__ == '__main__':
    sys.exit(main())
