# SPDX-License-Identifier: Apache-2.0
"""The benchmark's verdict: start-up drops apart, every lower rate clean in every repetition."""
import time
from types import SimpleNamespace

import pytest
from safedrive_bringup.background_load import BackgroundLoad
from safedrive_bringup.bench import (cpu_seconds, drop_counts, STARTUP_FRAMES, sustained_rate,
                                     verdict)


def _run(rate, steady, startup=0):
    return {'rate': rate, 'steady_drops': steady, 'startup_drops': startup}


def test_verdict_needs_this_and_every_lower_rate_clean_in_every_repetition():
    rates = [1, 2, 3, 4]
    clean = [_run(1, 0), _run(2, 0), _run(3, 0), _run(4, 5)]
    assert sustained_rate([clean, clean, clean], rates) == 3
    # Rate 2 dropped once in the second repetition: rate 3 being clean does not count.
    noisy = [_run(1, 0), _run(2, 1)]
    assert sustained_rate([clean, noisy, clean], rates) == 1
    # A lower rate that dropped decides even if a higher one was clean (the old verdict).
    assert sustained_rate([[_run(1, 2), _run(2, 0)]], [1, 2]) is None
    # Start-up drops do not count against a rate.
    assert sustained_rate([[_run(1, 0, startup=3)]], [1]) == 1
    # A rate one repetition never reached is not clean.
    assert sustained_rate([clean, [_run(1, 0)]], rates) == 1


def test_a_verdict_at_the_highest_rate_tried_says_the_limit_was_not_reached():
    assert verdict(4, [1, 2, 3, 4], 3).endswith('rate 4 (40 fps), the highest rate tried: its '
                                                'limit lies higher (--rates)')
    assert verdict(3, [1, 2, 3, 4], 3).endswith('rate 3 (30 fps)')
    assert verdict(None, [1, 2], 3).endswith(': none')


def test_drops_before_the_first_answer_are_start_up_within_a_second_only():
    stamps = list(range(30))
    recording = SimpleNamespace(messages={'danger': {s: None for s in stamps[3:] if s != 20}},
                                received={'detections': {s: 0 for s in stamps[2:]}})
    assert drop_counts(recording, stamps) == (3, 1, 2)
    # Detections the recorder missed (a late match) but a later stage's output proves.
    recording.received = {'detections': {s: 0 for s in stamps[5:]},
                          'ranged': {s: 0 for s in stamps[2:5]}}
    assert drop_counts(recording, stamps) == (3, 1, 2)
    nothing = SimpleNamespace(messages={'danger': {}}, received={'detections': {}})
    startup, steady, undetected = drop_counts(nothing, stamps)
    assert (startup, steady, undetected) == (STARTUP_FRAMES, 30 - STARTUP_FRAMES, 30)


def test_a_run_records_only_what_the_tables_need_and_times_the_player_while_it_plays(
        tmp_path):
    """One real run (the repository's bag at rate 4, graph without viz): the recording
    holds the tables' topics and no /clock or images; the player's CPU is that of its
    playing (decoding done before), a part of its whole process's."""
    import math
    from pathlib import Path

    from rosbags.rosbag2 import Reader
    from safedrive_bringup.bench import RECORDED_TOPICS, run_at_rate
    from safedrive_bringup.recording import source_image_stamps
    from safedrive_bringup.session import GraphSession

    bag = Path(__file__).resolve().parents[3] / 'bags' / 'kitti_2011_09_26_drive_0052'
    stamps = source_image_stamps(bag)
    with GraphSession(tmp_path, without=('viz',)) as session:
        session.wait_until_connected()
        run = run_at_rate(session, bag, 4.0, tmp_path, stamps)
        total_s, playing_s = session.player_total_cpu_s, session.player_cpu_s
    with Reader(tmp_path / 'rate_4') as reader:
        recorded = {c.topic for c in reader.connections}
    assert {'/detections', '/ranged_objects', '/tracks', '/danger'} <= recorded
    assert recorded <= set(RECORDED_TOPICS), recorded
    rows = (tmp_path / 'rate_4_published.csv').read_text().splitlines()
    assert len([r for r in rows if r.startswith('/camera/image_raw,')]) == len(stamps)
    assert 0.0 < playing_s < total_s, (playing_s, total_s)
    assert math.isfinite(run['cpu_percent']['player'])
    assert run['cpu_ms_per_frame']['detect'] > 1.0   # a real detector ran on every frame
    assert run['player_shifts'][0] >= 0 and run['player_shifts'][1] >= 0.0
    assert run['summary']['latency']['end to end (image -> danger)'][0] > 0


def test_background_load_keeps_its_share_of_a_cpu_busy_and_stops():
    with BackgroundLoad(0.5, processes=1) as load:
        (pid,) = load.pids
        time.sleep(0.5)                      # the spawned interpreter starts
        before = cpu_seconds(pid)
        time.sleep(1.0)
        used_s = cpu_seconds(pid) - before
    assert 0.3 < used_s < 0.75, used_s       # half a core, give or take the scheduler
    assert not load.pids
    with pytest.raises(ValueError, match='expected 0 <= share < 1'):
        BackgroundLoad(1.0)
    assert BackgroundLoad(0.0).describe() == 'no background load'
