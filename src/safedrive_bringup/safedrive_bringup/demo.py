# SPDX-License-Identifier: Apache-2.0
"""safedrive-demo: replay a bag through the whole graph and write the report under out/.

Starts the haptic device emulator on a pty, the graph's nodes (config/graph.yaml, or
--graph FILE) as separate processes through the launcher, and a recorder of every topic;
waits until the graph is connected; plays the bag with the real player (without the
--exclude-topic topics); lets the pipeline drain; stops everything cleanly; then writes
summary.txt, danger_timeline.png, birds_eye_frame_*.png and annotated.mp4 (H.264) from the
recording. Open the recording in Foxglove with config/foxglove_layout.json.
"""
import argparse
from pathlib import Path
import shutil
import sys

from safedrive_bringup.graph_config import GraphConfigError, load_graph
from safedrive_bringup.session import GraphError, GraphSession
from safedrive_common.paths import repo_root

DEFAULT_BAG = Path('bags') / 'kitti_2011_09_26_drive_0052'


def device_level_counts(log_path):
    """Level changes the emulated device reported (`SIM level ... new=N` lines)."""
    from safedrive_bringup.report import LEVEL_NAMES

    if not Path(log_path).is_file():
        return None
    counts = {}
    for line in Path(log_path).read_text().splitlines():
        if line.startswith('SIM level ') and 'new=' in line:
            value = line.split('new=')[1].split()[0]
            name = LEVEL_NAMES.get(int(value), value) if value.isdigit() else value
            counts[name] = counts.get(name, 0) + 1
    return counts


def run_demo(bag, out_dir, rate=1.0, video=True, graph_file=None, exclude_topics=()):
    bag, out_dir = Path(bag), Path(out_dir)
    if not rate > 0:
        raise ValueError(f'--rate must be > 0, not {rate}')
    if not (bag / 'metadata.yaml').is_file():
        raise FileNotFoundError(f'{bag}: not a rosbag2 folder (no metadata.yaml)')
    if graph_file is not None:
        load_graph(graph_file, {'HAPTICS_PORT': 'checked-before-start'})   # fails early
    recording = out_dir / 'recording'
    for old in (recording, out_dir / 'logs', out_dir / 'played_bag'):
        shutil.rmtree(old, ignore_errors=True)   # outputs of the previous demo run
    played = bag
    if exclude_topics:
        # The played bag without those topics (schemas, QoS, notes kept).
        from safedrive_bag_tools.bagio import filtered_copy
        played = out_dir / 'played_bag'
        filtered_copy(bag, played, exclude_topics)
    with GraphSession(out_dir, graph_file=graph_file) as session:
        session.wait_until_connected()
        session.record(recording)
        output = session.play(played, rate)
        print(output, end='', flush=True)
        session.stop_recording()

    from safedrive_bringup.report import format_summary, write_report
    summary, files = write_report(recording, out_dir, bag,
                                  device_level_counts(out_dir / 'logs' / 'haptics_sim.log'),
                                  video)
    print(format_summary(summary))
    print('\nOutputs:')
    for path in [recording, out_dir / 'logs', *files.values()]:
        print(f'  {path}')
    return 0


def positive_rate(text):
    """argparse type: a replay rate > 0, refused before anything starts."""
    try:
        rate = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'{text!r} is not a number') from None
    if not rate > 0:   # also NaN
        raise argparse.ArgumentTypeError(f'{text} must be > 0 (1 = real time)')
    return rate


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--bag', help='rosbag2 folder to replay (default: the bundled KITTI '
                        f'sample, <repository>/{DEFAULT_BAG})')
    parser.add_argument('--out', default='out', help='output folder')
    parser.add_argument('--rate', type=positive_rate, default=1.0,
                        help='replay rate (1 = real time; > 0)')
    parser.add_argument('--graph', metavar='FILE',
                        help='graph file (default: safedrive_bringup config/graph.yaml; '
                        'e.g. config/graph_camera_only.yaml)')
    parser.add_argument('--exclude-topic', nargs='+', default=[], metavar='TOPIC',
                        help='bag topics not to play (e.g. /vehicle/twist)')
    parser.add_argument('--no-video', action='store_true', help='skip the annotated mp4')
    args = parser.parse_args(argv)
    bag = args.bag
    if bag is None:
        root = repo_root()
        if root is None:
            parser.error(f'--bag is needed outside a safedrive checkout (no {DEFAULT_BAG})')
        bag = root / DEFAULT_BAG
    try:
        return run_demo(bag, args.out, args.rate, not args.no_video, args.graph,
                        args.exclude_topic)
    except (FileNotFoundError, GraphConfigError, GraphError, ValueError) as error:
        print(f'safedrive-demo: {error}', file=sys.stderr)
        return 2


if __name__ == '__main__':
    sys.exit(main())
