# SPDX-License-Identifier: Apache-2.0
"""The whole graph on real data: a short piece of KITTI drive 0052, converted in the test.

One graph session (emulator, the graph's nodes, recorder) serves every check; the checks that
kill a node come last.
"""
import json
import os
from pathlib import Path
import re
import signal
import subprocess
import time

import av
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
import numpy as np
import pytest
from rosbags.rosbag2 import Reader
from safedrive_bringup.recording import read_recording, source_image_stamps
from safedrive_bringup.report import write_report
from safedrive_bringup.session import executable, GraphSession
from safedrive_common.params import file_section
from safedrive_common.stamps import stamp_to_ns as stamp_ns

FRAMES = 30   # 3 s of drive 0052: the ego car visibly closes in on the lead car
DRIVE = 'raw/2011_09_26/2011_09_26_drive_0052_sync'


@pytest.fixture(scope='module')
def short_bag(kitti_dir, tmp_path_factory):
    """The first FRAMES frames of drive 0052 as a bag (JPEG, lidar ego speed)."""
    root = tmp_path_factory.mktemp('kitti') / '2011_09_26'
    drive = root / Path(DRIVE).name
    for name in ('calib_cam_to_cam.txt', 'calib_velo_to_cam.txt', 'calib_imu_to_velo.txt'):
        root.mkdir(parents=True, exist_ok=True)
        (root / name).symlink_to(kitti_dir / 'raw' / '2011_09_26' / name)
    for sensor, suffix in (('image_02', '.png'), ('velodyne_points', '.bin')):
        (drive / sensor / 'data').mkdir(parents=True)
        for index in range(FRAMES):
            name = f'{index:010d}{suffix}'
            (drive / sensor / 'data' / name).symlink_to(
                kitti_dir / DRIVE / sensor / 'data' / name)
    bag = tmp_path_factory.mktemp('bags') / 'drive_0052_short'
    subprocess.run([executable('safedrive-kitti2bag'), str(drive), '-o', str(bag),
                    '--compress', 'jpeg', '--ego-speed-from', 'lidar', '--no-progress'],
                   check=True, timeout=600)
    return bag


@pytest.fixture(scope='module')
def run(short_bag, tmp_path_factory):
    """Play the short bag once through the graph; keep the session for the kill tests."""
    out_dir = tmp_path_factory.mktemp('e2e')
    with GraphSession(out_dir) as session:
        session.wait_until_connected()
        session.record(out_dir / 'recording')
        session.play(short_bag, rate=1.0)
        session.stop_recording()
        recording = read_recording(out_dir / 'recording')
        yield session, recording, source_image_stamps(short_bag), out_dir


def test_every_image_gets_exactly_one_danger_with_its_stamp(run):
    _, recording, images, _ = run
    assert len(images) == FRAMES
    frames = dict(recording.danger_frames())
    answered = [stamp for stamp in images if stamp in frames]
    # Besides one message per frame, the danger node may only publish invalid ones (its
    # watchdog says so when no tracks arrive, e.g. before the bag starts).
    extra = [msg for stamp, msg in frames.items() if stamp not in set(images)]
    assert all(not msg.valid and msg.invalid_reason for msg in extra)
    repeated = [s for s in images if recording.stamp_counts['danger'][s] > 1]
    assert repeated == [], 'two /danger with the stamp of one image'
    dropped = len(images) - len(answered)
    print(f'{len(answered)} of {len(images)} frames answered, {dropped} dropped, '
          f'{len(extra)} watchdog messages')
    # Only the detector's image QoS (depth 1, a busy detector skips frames) may drop a
    # frame: each frame that was detected gets through every later stage.
    detected = set(recording.messages['detections'])
    assert [s for s in images if s in detected and s not in frames] == []
    assert dropped == len([s for s in images if s not in detected])
    assert dropped <= FRAMES // 2, 'most frames must get through at rate 1'
    # Until the danger node has matched the player's new /vehicle/twist publisher, it
    # rightly says it has no ego speed; from then on every frame must be valid.
    valid = [frames[stamp].valid for stamp in answered]
    assert True in valid[:10], [frames[s].invalid_reason for s in answered[:10]]
    assert all(valid[valid.index(True):]), [frames[s].invalid_reason for s in answered]


def test_the_sessions_subscription_table_matches_the_running_nodes(run):
    # The session waits for NODE_SUBSCRIPTIONS before it plays: a node input missing from
    # the table would go unwaited-for and lose its first messages under load.
    session = run[0]
    assert set(session.seen_subscriptions) == {'detect', 'ranging', 'tracker', 'danger',
                                               'haptics', 'viz'}
    assert session.seen_subscriptions == session.table_subscriptions


def lead_car(tracks_msg):
    """The nearest Car track ahead in the ego lane, or None."""
    ahead = [t for t in tracks_msg.tracks
             if t.class_name == 'Car' and abs(t.lateral_m) < 1.5 and t.longitudinal_m > 0]
    return min(ahead, key=lambda t: t.longitudinal_m, default=None)


def test_lead_car_detected_tracked_with_one_id_and_closing_in(run):
    _, recording, images, _ = run
    detections = recording.messages['detections']
    detected = [s for s in images if s in detections]   # frames the detector took
    assert len(detected) >= FRAMES // 2
    assert all(any(d.class_name == 'Car' for d in detections[s].detections) for s in detected)
    leads = [(s, lead_car(msg)) for s, msg in sorted(recording.messages['tracks'].items())]
    leads = [(s, t) for s, t in leads if t is not None]
    ids = [t.id for _, t in leads]
    print('lead car ids per frame:', ids)
    main_id = max(set(ids), key=ids.count)
    assert ids.count(main_id) >= len(detected) - 3, ids
    assert len(set(ids[2:])) == 1, f'lead car changed id: {ids}'
    times = np.array([(s - leads[0][0]) * 1e-9 for s, t in leads if t.id == main_id])
    ranges = np.array([t.longitudinal_m for _, t in leads if t.id == main_id])
    slope = np.polyfit(times, ranges, 1)[0]
    print(f'lead car range {ranges[0]:.1f} m -> {ranges[-1]:.1f} m, slope {slope:.2f} m/s')
    assert 1.0 < ranges.min() and ranges.max() < 40.0
    assert slope < -0.2, 'the ego car closes in: the lead car range must decrease'


def test_demo_report_from_the_recorded_run(run, short_bag):
    _, recording, images, out_dir = run
    (out_dir / 'report_test').mkdir()
    summary, files = write_report(out_dir / 'recording', out_dir / 'report_test', short_bag)
    answered = sum(1 for s in images if s in recording.messages['danger'])
    assert summary['frames_in'] == FRAMES
    assert summary['frames_with_danger'] == answered
    assert summary['dropped_frames'] == FRAMES - answered
    assert sum(summary['danger_levels'].values()) == answered
    e2e = summary['latency']['end to end (image -> danger)']
    assert e2e[0] == answered and 0 < e2e[1] <= e2e[2]
    assert files['summary'].read_text().startswith('frames in (camera images):')
    for name, path in files.items():
        assert path.stat().st_size > 0, name
    assert "ego speed source:                 the bag's /vehicle/twist (lidar:" in \
        files['summary'].read_text()
    with av.open(str(files['video'])) as video:   # H.264 that browsers play
        stream = video.streams.video[0]
        assert (stream.codec_context.name, stream.codec_context.pix_fmt) == ('h264', 'yuv420p')
        assert sum(1 for _ in video.decode(stream)) == recording.counts['image']


def decoded_topics(bag):
    """{topic: [message]} decoded by mcap + mcap-ros2-support from the bag's own schemas
    (what Foxglove does: nothing of this project's type store is used)."""
    [mcap_file] = Path(bag).glob('*.mcap')
    topics = {}
    with open(mcap_file, 'rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        for schema, channel, _, msg in reader.iter_decoded_messages(
                topics=['/viz/image_markers', '/viz/tracks', '/tf_static']):
            topics.setdefault(channel.topic, []).append((schema.name, msg))
    return topics


def test_the_recording_holds_overlays_markers_and_tf_that_decode(run):
    """What the Foxglove layout shows: image markers, 3D markers, transforms, D."""
    _, recording, images, out_dir = run
    topics = decoded_topics(out_dir / 'recording')
    image_markers = topics['/viz/image_markers']
    assert {name for name, _ in image_markers} == {'visualization_msgs/msg/ImageMarker'}
    stamps = {stamp_ns(m.header.stamp) for _, m in image_markers}
    assert stamps <= set(images) | set(recording.messages['tracks'])
    answered = [s for s in images if s in recording.messages['danger']]
    unexplained = undrawn_beyond_display_rate(answered, stamps, recording.received['danger'])
    assert len(unexplained) <= 1, f'answered frames without an overlay: {unexplained}'
    assert len(stamps & set(answered)) >= len(answered) // 2
    assert all(m.header.frame_id == 'camera_optical_frame' and m.type == 2   # LINE_LIST
               and len(m.points) == len(m.outline_colors) for _, m in image_markers)
    assert sum(len(m.points) for _, m in image_markers) > 0
    by_stamp = {stamp_ns(m.markers[0].header.stamp): m for _, m in topics['/viz/tracks']}
    checked = 0
    for stamp, tracks in recording.messages['tracks'].items():
        if stamp in by_stamp:
            markers = by_stamp[stamp].markers
            assert markers[0].action == 3   # DELETEALL, then this frame's tracks
            cubes = {m.id for m in markers if m.ns == 'tracks'}
            assert cubes == {t.id for t in tracks.tracks}
            assert all(m.header.frame_id == 'base_link' for m in markers[1:])
            checked += 1
    unexplained = undrawn_beyond_display_rate(answered, set(by_stamp),
                                              recording.received['danger'])
    assert len(unexplained) <= 1, f'answered frames without 3D markers: {unexplained}'
    assert checked >= len(answered) // 2
    edges = {(t.header.frame_id, t.child_frame_id) for _, m in topics['/tf_static']
             for t in m.transforms}
    # the viz node's mount edge, and the bag's KITTI chain replayed latched by the player
    assert edges == {('base_link', 'camera_optical_frame'),
                     ('camera_optical_frame', 'velodyne'), ('velodyne', 'imu'),
                     ('imu', 'gps')}, edges
    with Reader(out_dir / 'recording') as reader:
        offered = {c.topic: c.ext.offered_qos_profiles for c in reader.connections}
    assert {q.durability.name for q in offered['/tf_static']} == {'TRANSIENT_LOCAL'}
    # the player's offered QoS, not the recorder's best-effort subscription
    assert {q.reliability.name for q in offered['/camera/image_raw']} == {'RELIABLE'}
    layout = json.loads(LAYOUT.read_text())
    shown = {LAYOUT_TOPIC.match(path).group(0) for path in _layout_topics(layout)}
    assert shown <= set(offered), f'layout topics not recorded: {shown - set(offered)}'


VIZ_MAX_RATE_HZ = file_section(Path(__file__).resolve().parents[1] / 'src' / 'safedrive_viz'
                               / 'config' / 'params.yaml', 'viz')['max_rate_hz']


def undrawn_beyond_display_rate(answered, drawn, danger_received_ns):
    """Answered frames that viz did not draw although the display rate (max_rate_hz, steady
    clock) allowed it: their danger reached the recorder more than 1 / max_rate_hz (plus
    scheduling slack) after the last drawn frame's."""
    min_gap_ns = 1e9 / VIZ_MAX_RATE_HZ + 40e6
    last_drawn_ns, unexplained = None, []
    for stamp in answered:
        if stamp in drawn:
            last_drawn_ns = danger_received_ns[stamp]
        elif last_drawn_ns is None or danger_received_ns[stamp] - last_drawn_ns > min_gap_ns:
            unexplained.append(stamp)
    return unexplained


LAYOUT = Path(__file__).resolve().parents[1] / 'src' / 'safedrive_bringup' / 'config' \
    / 'foxglove_layout.json'
LAYOUT_TOPIC = re.compile(r'^/[^.]+')


def _layout_topics(layout):
    """Every topic (or message path) a panel of the Foxglove layout reads."""
    for config in layout['configById'].values():
        image = config.get('imageMode', {})
        yield from (t for t in (image.get('imageTopic'), image.get('calibrationTopic')) if t)
        yield from image.get('annotations', {})
        yield from (t for t, c in config.get('topics', {}).items() if c.get('visible'))
        yield from (p['value'] for p in config.get('paths', []))


def test_the_foxglove_layout_is_whole():
    layout = json.loads(LAYOUT.read_text())

    def panels(node):
        if isinstance(node, str):
            return [node]
        return panels(node['first']) + panels(node['second'])
    assert sorted(panels(layout['layout'])) == sorted(layout['configById'])
    kinds = {panel.split('!')[0] for panel in layout['configById']}
    assert kinds == {'Image', '3D', 'Plot'}
    assert '/danger.max_danger' in set(_layout_topics(layout))


def sim_lines(out_dir, event):
    log = Path(out_dir) / 'logs' / 'haptics_sim.log'
    return [line for line in log.read_text().splitlines() if line.startswith(f'SIM {event} ')]


def field(line, key):
    return line.split(f'{key}=')[1].split()[0]


def test_killing_the_danger_node_fires_the_haptic_watchdog(run, short_bag):
    session, _, _, out_dir = run
    player = subprocess.Popen([executable('safedrive-play'), str(short_bag), '--decompress'],
                              env=os.environ.copy(), stdout=subprocess.DEVNULL,
                              stderr=subprocess.STDOUT)
    try:
        # Between replays the danger node says its data is stale, so the device shows the
        # fault pattern; wait until good data has cleared it.
        deadline = time.monotonic() + 20.0
        while field(sim_lines(out_dir, 'level')[-1], 'new') == 'F':
            assert time.monotonic() < deadline, 'the replay never cleared the fault pattern'
            time.sleep(0.05)
        time.sleep(0.5)
        faults_before = len([x for x in sim_lines(out_dir, 'level') if field(x, 'new') == 'F'])
        danger = session.launcher.children['danger']
        os.killpg(danger.pid, signal.SIGKILL)
        killed_at = time.monotonic()
        danger.wait(10)
        deadline = killed_at + 5.0
        faults = []
        while time.monotonic() < deadline:
            faults = [x for x in sim_lines(out_dir, 'level') if field(x, 'new') == 'F']
            if len(faults) > faults_before:
                break
            time.sleep(0.05)
    finally:
        player.wait(60)
    assert len(faults) > faults_before, 'the device never got the fault pattern'
    delay_s = float(field(faults[-1], 't_mono')) - killed_at
    print(f'fault pattern on the device {delay_s * 1e3:.0f} ms after the danger node died')
    # watchdog_timeout_s (0.3 s) counts from the last /danger, which came <= 0.1 s before
    # the kill; allow one watchdog tick and scheduling on a loaded 2-core machine.
    assert delay_s < 0.3 + 0.2


@pytest.mark.parametrize('node, bad_parameter, named', [
    ('safedrive-detect', 'input_width:=100', 'input_width'),
    ('safedrive-ranging', 'camera_height_m:=-1.0', 'camera_height_m'),
    ('safedrive-tracker', 'method:=nearest', 'method'),
    ('safedrive-danger', 'profile:=reckless', 'profile'),
    ('safedrive-haptics', 'heartbeat_hz:=0.0', 'heartbeat_hz'),
])
def test_a_node_with_a_wrong_parameter_exits_with_a_clear_message(node, bad_parameter, named):
    result = subprocess.run([executable(node), '--ros-args', '-p', bad_parameter],
                            capture_output=True, text=True, timeout=120)
    output = result.stdout + result.stderr
    assert result.returncode == 2, output
    assert named in output and 'Traceback' not in output, output
    assert len(output.strip().splitlines()) <= 3, output


@pytest.mark.parametrize('args, words', [
    (['--rate', '0'], 'argument --rate: 0 must be > 0'),
    (['--rate', '-2'], 'argument --rate: -2 must be > 0'),
    (['--graph', '/no/such/graph.yaml'], '/no/such/graph.yaml'),
    (['--bag', '/no/such/bag'], '/no/such/bag: not a rosbag2 folder'),
])
def test_demo_refuses_bad_arguments_before_anything_starts(tmp_path, args, words):
    result = subprocess.run([executable('safedrive-demo'), '--out', str(tmp_path / 'out'),
                             *args], capture_output=True, text=True, timeout=60,
                            cwd=tmp_path)
    assert result.returncode == 2, result.stdout + result.stderr
    assert words in result.stderr and 'Traceback' not in result.stderr, result.stderr
    assert not (tmp_path / 'out' / 'logs').exists(), 'the graph was started'


def test_demo_default_bag_is_the_repositorys_from_any_directory(tmp_path, monkeypatch):
    from safedrive_bringup import demo

    calls = []
    monkeypatch.setattr(demo, 'run_demo', lambda *args: calls.append(args) or 0)
    monkeypatch.chdir(tmp_path)
    assert demo.main(['--exclude-topic', '/vehicle/twist']) == 0
    [(bag, _, rate, _, graph, exclude)] = calls
    assert bag == Path(__file__).resolve().parents[1] / 'bags' / 'kitti_2011_09_26_drive_0052'
    assert (bag / 'metadata.yaml').is_file()
    assert (rate, graph, exclude) == (1.0, None, ['/vehicle/twist'])
