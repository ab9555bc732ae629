# SPDX-License-Identifier: Apache-2.0
"""safedrive-bench: the whole graph's sustained rate, latency, CPU and memory, per configuration.

For each configuration (detector settings; `default` = the shipped params.yaml files) and
each repetition, interleaved (A, B, A, B, ...), so that a change in the machine's load
hits every configuration alike:
1. the detector core in this process, graph stopped: bare inference (onnxruntime's run
   on a prepared input) and Detector.detect() (letterbox + inference + decoding + NMS),
   median ms over real frames of drive 0052;
2. the graph (emulator + five nodes) started with that configuration, the bag replayed at
   each rate in turn (rate 1 = real time, 10 Hz), recorded; a repetition stops going
   faster after the first rate that dropped frames in steady state.
Per run: dropped frames (camera frames with no /danger of the same stamp), split into
start-up drops (before the first answered frame) and steady drops (after it), the frames
the detector itself never answered, per-stage and end-to-end latency (recorder clock),
CPU of each node over the replay (the player's own: while it played; it decodes the bag's
images before the first frame, as a camera driver hands over raw frames). Verdict per
configuration: the highest rate at which this and every lower rate had no steady drop in
every repetition. Prints the tables (headed by the CPU they ran on) and writes them to
OUT/bench.txt. `--background-load SHARE` keeps SHARE of every CPU busy with other work
throughout (background_load.py), as on a busier or slower machine.
"""
import argparse
import os
from pathlib import Path
import shutil
import sys
import time

import numpy as np

from safedrive_bringup.background_load import BackgroundLoad
from safedrive_bringup.recording import read_recording, source_image_stamps
from safedrive_bringup.report import summarize
from safedrive_bringup.session import GraphError, GraphSession
from safedrive_common.machine import cpu_description

NODES = ('detect', 'ranging', 'tracker', 'danger', 'haptics')
TOOLS = ('player', 'recorder')   # measuring tools, not part of the graph
# Named detector configurations (parameter overrides of the detect node).
CONFIGS = {
    'default': {},
    'threads1': {'threads': 1},
    'threads2': {'threads': 2},
    'fp32-640': {'precision': 'fp32', 'input_width': 640, 'input_height': 192,
                 'band_height_px': 0, 'threads': 2},      # the previous default
    'int8-640': {'precision': 'int8', 'input_width': 640, 'input_height': 192,
                 'band_height_px': 0, 'threads': 1},      # the default without its band
    'int8-640-band128': {'precision': 'int8', 'input_width': 640, 'input_height': 192,
                         'band_height_px': 128, 'band_width_px': 640, 'threads': 1},
    'int8-832-t1': {'precision': 'int8', 'input_width': 832, 'input_height': 256,
                    'band_height_px': 0, 'threads': 1},
    'int8-832-t2': {'precision': 'int8', 'input_width': 832, 'input_height': 256,
                    'band_height_px': 0, 'threads': 2},
}
RECORDED_TOPICS = ('/detections', '/ranged_objects', '/tracks', '/danger', '/eba/request',
                   '/vehicle/twist')
RECORDER_SETTLE_S = 1.5
STARTUP_FRAMES = 10   # 1 s of camera frames at 10 Hz
KITTI_FRAMES = Path('raw') / '2011_09_26' / '2011_09_26_drive_0052_sync' / 'image_02' / 'data'


def cpu_seconds(pid):
    """User + system CPU time of a process so far [s] (from /proc/<pid>/stat)."""
    try:
        fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    except OSError:
        return float('nan')
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def peak_memory_mb(pid):
    """Peak resident set size of a process [MB] (VmHWM)."""
    try:
        for line in Path(f'/proc/{pid}/status').read_text().splitlines():
            if line.startswith('VmHWM:'):
                return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return float('nan')


def drop_counts(recording, source_stamps):
    """(start-up drops, steady drops, frames without detections) of one run.

    Start-up drops: frames before the first answered one, within the first STARTUP_FRAMES
    (a late subscription match); every other unanswered frame is a steady drop, so a run
    that answers nothing has no clean start-up but STARTUP_FRAMES, the rest steady.
    Frames without detections: no output of any stage with the frame's stamp (one of a later
    stage proves the detector answered, when the recorder missed the detections).
    """
    answered = recording.messages['danger']
    first = next((i for i, s in enumerate(source_stamps) if s in answered), len(source_stamps))
    first = min(first, STARTUP_FRAMES)
    steady = sum(1 for s in source_stamps[first:] if s not in answered)
    stages = [recording.received.get(kind, {}) for kind in ('detections', 'ranged', 'tracks')]
    undetected = sum(1 for s in source_stamps
                     if s not in answered and not any(s in stage for stage in stages))
    return first, steady, undetected


def run_at_rate(session, bag, rate, out_dir, source_stamps):
    pids = session.node_pids()
    recording_dir = out_dir / f'rate_{rate:g}'
    shutil.rmtree(recording_dir, ignore_errors=True)
    # Only what the tables need is recorded: not the raw images (writing 1.4 MB a frame would
    # load the machine the graph runs on; the player logs when it published each one
    # instead), nor /clock (about 40 messages a second more for the recorder to write).
    session.record(recording_dir, topics=RECORDED_TOPICS)
    # The recorder's subscriptions are known to the graph now, but each publisher still has
    # to match them (measured: up to 2 s on a loaded machine, whose first outputs the
    # recorder then misses); the player itself waits for its own matches.
    time.sleep(RECORDER_SETTLE_S)
    publish_log = out_dir / f'rate_{rate:g}_published.csv'
    pids['recorder'] = session.recorder.pid
    before = {name: cpu_seconds(pid) for name, pid in pids.items()}
    session.play(bag, rate, drain_s=2.0, publish_log=publish_log)
    # CPU over the time the bag was playing (the waits before and after cost next to none).
    published_ns = [int(line.rsplit(',', 1)[1])
                    for line in publish_log.read_text().splitlines()]
    wall_s = (max(published_ns) - min(published_ns)) * 1e-9 + 0.1035 / rate
    cpu_s = {name: cpu_seconds(pid) - before[name] for name, pid in pids.items()}
    cpu_s['player'] = session.player_cpu_s   # while playing (the bag was preloaded)
    cpu = {name: 100.0 * seconds / wall_s for name, seconds in cpu_s.items()}
    # Per camera frame: robust to the machine's other load, unlike the drop counts.
    cpu_ms = {name: 1e3 * seconds / len(source_stamps) for name, seconds in cpu_s.items()}
    session.stop_recording()
    recording = read_recording(recording_dir, keep=('danger',), publish_log=publish_log)
    summary = summarize(recording, source_stamps)
    startup, steady, undetected = drop_counts(recording, source_stamps)
    return {'rate': rate, 'fps': 10.0 * rate, 'summary': summary, 'cpu_percent': cpu,
            'cpu_ms_per_frame': cpu_ms, 'startup_drops': startup, 'steady_drops': steady,
            'undetected': undetected, 'player_shifts': session.player_shifts}


def detect_parameters(overrides):
    """The detect node's parameters: its params.yaml with `overrides` applied."""
    from safedrive_common.params import file_section
    from safedrive_common.paths import package_share
    params = file_section(package_share('safedrive_detect') / 'config' / 'params.yaml',
                          'detect')
    return dict(params, **overrides)


def time_core(overrides, frames, repeats=2):
    """(bare inference ms, Detector.detect() ms), medians, for the node's configuration."""
    from dataclasses import fields
    from safedrive_detect.detector import Detector, DetectorConfig
    names = {f.name for f in fields(DetectorConfig)}
    params = detect_parameters(overrides)
    detector = Detector(DetectorConfig(**{k: v for k, v in params.items() if k in names}))
    for rgb in frames[:3]:
        detector.detect(rgb)
    bare, full = [], []
    for _ in range(repeats):
        for rgb in frames:
            start = time.perf_counter()
            detector.detect(rgb)
            full.append(time.perf_counter() - start)
            bare.append(detector.last_timings_ms['inference'] / 1e3)
    return 1e3 * float(np.median(bare)), 1e3 * float(np.median(full))


def load_frames(kitti_dir, count=20):
    import cv2
    paths = sorted((Path(kitti_dir) / KITTI_FRAMES).glob('*.png'))[::4][:count]
    return [np.ascontiguousarray(cv2.imread(str(p))[..., ::-1]) for p in paths]


def graph_round(name, bag, rates, out_dir, source_stamps, without=()):
    """Start the graph with configuration `name`, replay at each rate; runs and memory."""
    runs = []
    with GraphSession(out_dir, parameters={'detect': CONFIGS[name]},
                      without=without) as session:
        session.wait_until_connected()
        for rate in rates:
            run = run_at_rate(session, bag, rate, out_dir, source_stamps)
            runs.append(run)
            session.say(f"{name} rate {rate:g}: {run['steady_drops']} dropped in steady "
                        f"state, {run['startup_drops']} at start-up")
            if run['steady_drops']:
                break
        memory = {n: peak_memory_mb(session.node_pids()[n]) for n in NODES}
    return runs, memory


def sustained_rate(rounds, rates):
    """Highest rate at which it and every lower rate had no steady drop in every round."""
    best = None
    for rate in sorted(rates):
        results = [next((r for r in runs if r['rate'] == rate), None) for runs in rounds]
        if any(r is None or r['steady_drops'] for r in results):
            break
        best = rate
    return best


def verdict(best, rates, repeats):
    """The verdict line of a configuration whose sustained_rate is `best`."""
    rate = f'rate {best:g} ({10 * best:.0f} fps)' if best else 'none'
    text = (f'sustained without a steady-state drop in all {repeats} repetitions (this rate '
            f'and every lower one): {rate}')
    if best is not None and best == max(rates):   # the limit was not reached
        text += ', the highest rate tried: its limit lies higher (--rates)'
    return text


def _median(values):
    values = [v for v in values if np.isfinite(v)]
    return float(np.median(values)) if values else float('nan')


def format_tables(results, rates, frames, repeats, machine):
    lines = [f'safedrive benchmark: {frames} camera frames per run (drive 0052), nominal 10 Hz '
             f'at rate 1; {repeats} repetitions per configuration, interleaved', machine, '']
    lines.append('detector: bare inference vs Detector.detect() (this process, graph stopped) '
                 'vs the node in the graph (image -> detections p50 at rate 1) [ms]')
    lines.append(f'{"config":<16}{"bare":>8}{"detect()":>10}{"node":>8}'
                 f'{"detect/bare":>13}{"node/detect":>13}   overrides')
    for name, result in results.items():
        bare = _median([b for b, _ in result['core']])
        full = _median([f for _, f in result['core']])
        node = _median([runs[0]['summary']['latency']['image -> detections'][1]
                        for runs in result['rounds'] if runs])
        lines.append(f'{name:<16}{bare:>8.1f}{full:>10.1f}{node:>8.1f}{full / bare:>13.2f}'
                     f'{node / full:>13.2f}   {CONFIGS[name] or "(params.yaml)"}')
    every = [r for result in results.values() for rs in result['rounds'] for r in rs]
    extra = sorted({n for r in every for n in r['cpu_percent']} - set(NODES) - set(TOOLS))
    columns = list(NODES) + extra + list(TOOLS)   # extra: other graph processes (viz, sim)
    lines += ['', 'per run: steady drops (start-up drops) per repetition; medians over '
              'repetitions of e2e latency and CPU (% of one core)',
              f'{"config":<16}{"rate":>5}{"fps":>5}  {"drops (start-up)":<22}{"no det":>7}'
              f'{"e2e p50":>9}{"e2e p95":>9}  ' + ''.join(f'{n[:8]:>9}' for n in columns)]
    for name, result in results.items():
        for rate in rates:
            runs = [r for rs in result['rounds'] for r in rs if r['rate'] == rate]
            if not runs:
                continue
            drops = ' '.join(f"{r['steady_drops']}({r['startup_drops']})" for r in runs)
            e2e = [r['summary']['latency']['end to end (image -> danger)'] for r in runs]
            lines.append(
                f'{name:<16}{rate:>5g}{10 * rate:>5.0f}  {drops:<22}'
                f"{_median([r['undetected'] for r in runs]):>7.0f}"
                f'{_median([e[1] for e in e2e]):>9.1f}{_median([e[2] for e in e2e]):>9.1f}  '
                + ''.join(f"{_median([r['cpu_percent'].get(n, np.nan) for r in runs]):>9.0f}"
                          for n in columns))
    lines += ['', 'CPU per camera frame [ms] (medians over repetitions; graph: its processes, '
              'without the player and recorder)',
              f'{"config":<16}{"rate":>5}{"fps":>5}' + ''.join(f'{n[:8]:>9}' for n in columns)
              + f'{"graph":>9}']
    for name, result in results.items():
        for rate in rates:
            runs = [r for rs in result['rounds'] for r in rs if r['rate'] == rate]
            if not runs:
                continue
            per = {n: _median([r['cpu_ms_per_frame'].get(n, np.nan) for r in runs])
                   for n in columns}
            graph = sum(v for n, v in per.items() if n not in TOOLS and np.isfinite(v))
            lines.append(f'{name:<16}{rate:>5g}{10 * rate:>5.0f}'
                         + ''.join(f'{per[n]:>9.1f}' for n in columns) + f'{graph:>9.1f}')
    behind = [f"{name} rate {r['rate']:g} repetition {k + 1}: {r['player_shifts'][0]} "
              f"time(s), {r['player_shifts'][1]:.0f} ms" for name, result in results.items()
              for k, rs in enumerate(result['rounds']) for r in rs
              if r.get('player_shifts', (0, 0))[0]]
    lines += ['', 'player fell behind (a stalled instrument; its schedule moved, no burst): '
              + ('; '.join(behind) if behind else 'never')]
    first = next(iter(results.values()))
    base = next((r for rs in first['rounds'] for r in rs if r['rate'] == rates[0]), None)
    if base is not None:
        lines += ['', f'per-stage latency, {next(iter(results))}, rate {rates[0]:g}, first '
                  'repetition        frames   p50 ms   p95 ms   max ms',
                  '(image: player publish time; the rest: recorder receive time; one clock)']
        for stage, (count, p50, p95, worst) in base['summary']['latency'].items():
            lines.append(f'  {stage:<45} {count:>6} {p50:>8.1f} {p95:>8.1f} {worst:>8.1f}')
    lines.append('')
    for name, result in results.items():
        memory = result['memory']
        lines.append(f'{name}: peak memory (VmHWM) ' + ', '.join(
            f'{n} {memory.get(n, float("nan")):.0f} MB' for n in NODES))
    lines.append('')
    for name, result in results.items():
        best = sustained_rate(result['rounds'], rates)
        lines.append(f'{name}: {verdict(best, rates, repeats)}')
    return '\n'.join(lines)


def _rounds(repeats, names, frames, results, bag, rates, out_dir, source_stamps, without):
    """Every repetition, the configurations interleaved within each (A, B, A, B)."""
    for repeat in range(repeats):
        for name in names:
            if frames:
                results[name]['core'].append(time_core(CONFIGS[name], frames))
            runs, memory = graph_round(name, bag, rates, out_dir, source_stamps, without)
            results[name]['rounds'].append(runs)
            results[name]['memory'] = memory
            print(f'[bench] {name} repetition {repeat + 1}: ' + ', '.join(
                f"rate {r['rate']:g} {r['steady_drops']}({r['startup_drops']})"
                for r in runs), flush=True)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--bag', default='bags/kitti_2011_09_26_drive_0052')
    parser.add_argument('--out', default='out')
    parser.add_argument('--rates', default='1,2,3,4',
                        help='comma-separated replay rates, tried in order until one drops '
                             'frames in steady state')
    parser.add_argument('--repeats', type=int, default=3, help='repetitions per configuration')
    parser.add_argument('--configs', default='default,threads2,fp32-640',
                        help=f'comma-separated configurations: {", ".join(CONFIGS)}')
    parser.add_argument('--kitti', default=str(Path(__file__).resolve().parents[4] / 'shared' /
                                               'kitti'),
                        help='KITTI folder for the detector core timing (skipped if absent)')
    parser.add_argument('--background-load', type=float, default=0.0, metavar='SHARE',
                        help='keep SHARE (0-0.9) of every CPU busy with other work while the '
                             'graph runs, as on a slower or busier machine (default 0)')
    parser.add_argument('--without', default='',
                        help='comma-separated optional graph processes to leave out '
                             '(e.g. viz, the display node)')
    args = parser.parse_args(argv)
    without = tuple(n for n in args.without.split(',') if n)
    bag, out_dir = Path(args.bag), Path(args.out) / 'bench'
    if not (bag / 'metadata.yaml').is_file():
        print(f'safedrive-bench: {bag}: not a rosbag2 folder (no metadata.yaml)',
              file=sys.stderr)
        return 2
    if not 0.0 <= args.background_load <= 0.9:
        print(f'safedrive-bench: --background-load {args.background_load}: expected a share '
              'of each CPU from 0 to 0.9', file=sys.stderr)
        return 2
    names = args.configs.split(',')
    unknown = [n for n in names if n not in CONFIGS]
    if unknown:
        print(f'safedrive-bench: unknown configuration {unknown}; known: {list(CONFIGS)}',
              file=sys.stderr)
        return 2
    rates = [float(r) for r in args.rates.split(',')]
    source_stamps = source_image_stamps(bag)
    frames = load_frames(args.kitti) if (Path(args.kitti) / KITTI_FRAMES).is_dir() else []
    results = {n: {'core': [], 'rounds': [], 'memory': {}} for n in names}
    load = BackgroundLoad(args.background_load)
    machine = f'{cpu_description()} at start; {load.describe()}'
    try:
        with load:
            _rounds(args.repeats, names, frames, results, bag, rates, out_dir, source_stamps,
                    without)
    except GraphError as error:
        print(f'safedrive-bench: {error}', file=sys.stderr)
        return 1
    for result in results.values():
        if not result['core']:
            result['core'] = [(float('nan'), float('nan'))]
    table = format_tables(results, rates, len(source_stamps), args.repeats, machine)
    if without:
        table = f'graph without: {", ".join(without)}\n' + table
    print(table)
    (Path(args.out) / 'bench.txt').write_text(table + '\n')
    print(f"\nwritten to {Path(args.out) / 'bench.txt'}")
    return 0


if __name__ == '__main__':
    sys.exit(main())
