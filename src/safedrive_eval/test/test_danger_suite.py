# SPDX-License-Identifier: Apache-2.0
"""Closed-loop suite: truth -> measured ranging noise -> kalman tracker -> danger.

The default profile's targets (issues 6 and 14) are asserted on every noise seed (3 here;
`safedrive-danger-scenarios --seeds 20` for the README). The suite is deterministic (fixed
seeds), so every expected failure is strict: a target that the ranging noise puts out of
reach (targets.braking_snr below SNR_NEEDED) and still fails on these seeds, or a known
miss (KNOWN_MISSES, cause in the README). Should one start to pass, the test says so and
its mark goes; a low-SNR target the test seeds meet anyway is in MET_DESPITE_LOW_SNR and
asserted as any other.
"""
from collections import defaultdict
import math

import pytest

from safedrive_common.scenarios import NoiseModel
from safedrive_danger.config import DangerConfig
from safedrive_danger.paper import stopping_distance_m
from safedrive_eval.danger import ncap
from safedrive_eval.danger.report import main as report_main
from safedrive_eval.danger.suite import default_noise, run_suite, target_ttc_s
from safedrive_eval.danger.targets import braking_snr, latest_warning_after_onset_s, targets

SEEDS = range(3)
SPECS = ncap.all_scenarios()
NOISE = default_noise()
SNR_NEEDED = 3.0

# Misses that are not out of reach by the SNR arithmetic and fail on the test seeds;
# causes in the README (20 seeds).
_LAG = ('the constant-velocity filter lags the braking lead (about 5 m/s 1.2 s after the '
        'onset at -6 m/s2) and in some runs loses it; the onset fit alone does not reach '
        'its significance in time')
KNOWN_MISSES = {
    ('lead brakes -4 m/s2, 20 m, 50 km/h', 'first warning >= 2.1 s before impact'): _LAG,
    ('lead brakes -4 m/s2, 30 m, 50 km/h', 'first warning >= 2.1 s before impact'): _LAG,
    ('lead brakes -6 m/s2, 30 m, 50 km/h', 'first warning >= 2.1 s before impact'): _LAG,
    ('lead brakes -8 m/s2, 30 m, 50 km/h', 'first warning >= 2.1 s before impact'): _LAG,
}


# Low-SNR targets that the test seeds meet all the same (worst of 20 seeds: README).
MET_DESPITE_LOW_SNR = set()


def test_mark_lists_name_real_targets():
    names = {(spec.name, name) for spec in SPECS for name, _ in targets(spec)}
    assert set(KNOWN_MISSES) <= names and MET_DESPITE_LOW_SNR <= names
    assert not set(KNOWN_MISSES) & MET_DESPITE_LOW_SNR


@pytest.fixture(scope='module')
def runs():
    grouped = defaultdict(list)
    for result in run_suite(SPECS, SEEDS, noise=NOISE):
        grouped[result.scenario, result.profile].append(result)
    return grouped


def _out_of_reach(spec, name):
    """A warning-timing target of a braking target that ranging cannot see in time.

    Not when the headway warning is on before the onset (CCRb at 12 m: 0.86 s gap).
    """
    timing = 'after braking' in name or (name.startswith('first warning >=')
                                         and name.endswith('before impact'))
    if not timing or 'brake_start_s' not in spec.events:
        return False
    gap_s = spec.actors[0].x.position_m / spec.ego_speed_mps
    return gap_s >= DangerConfig().headway_warning_s and braking_snr(spec, NOISE) < SNR_NEEDED


def target_cases():
    for spec in SPECS:
        for name, check in targets(spec):
            marks = []
            if _out_of_reach(spec, name) and (spec.name, name) not in MET_DESPITE_LOW_SNR:
                marks.append(pytest.mark.xfail(strict=True, reason=(
                    f'{spec.name}: within {latest_warning_after_onset_s(spec):.2f} s of the '
                    'onset the braking moves the target by less than the range noise: '
                    f'best-case SNR {braking_snr(spec, NOISE):.2f} < {SNR_NEEDED} (README)')))
            elif (spec.name, name) in KNOWN_MISSES:
                marks.append(pytest.mark.xfail(strict=True,
                                               reason=KNOWN_MISSES[spec.name, name]))
            yield pytest.param(spec, name, check, marks=marks, id=f'{spec.name}: {name}')


@pytest.mark.parametrize('spec, name, check', list(target_cases()))
def test_default_profile_meets_target(runs, spec, name, check):
    results = runs[spec.name, 'default']
    assert len(results) == len(SEEDS)
    assert check(results), [(r.seed, r.first_warning_s, r.ttc_first_warning_s,
                             r.warning_before_impact_s, r.lead_before_crossing_s, r.eba_s,
                             r.max_level) for r in results]


def test_every_collision_scenario_collides_and_non_collision_ones_do_not(runs):
    for spec in SPECS:
        expected = spec.group not in ncap.NON_COLLISION_GROUPS
        assert all(r.collision == expected for r in runs[spec.name, 'default']), spec.name


def test_the_issue_cases_fail_the_paper_profile_but_not_the_default(runs):
    # Close passes: the paper's danger zone (abs(y) <= 2 m) holds the cyclist and the
    # walker, and its stopping distance warns (level >= 2); the default passes them.
    for name in ('pass cyclist 15 km/h at 0.5 m, ego 30 km/h',
                 'pass pedestrian 5 km/h at 0.5 m, ego 30 km/h'):
        assert any(r.max_level >= 2 for r in runs[name, 'paper']), name
        assert all(r.max_level <= 1 for r in runs[name, 'default']), name


def test_paper_profile_brakes_behind_a_lead_car_closer_than_its_stopping_distance(runs):
    # 80 km/h: s = 22.2 m/s * 1 s + 22.2^2 / (2 * 0.8 * 9.81) = 53.7 m > 44.4 m gap: D = 9.6
    # and more with the noise, so the paper warns level 3 / EBA all along; at 50 km/h
    # s = 26.2 m < 27.8 m gap: D = 4.2 on average; the 2.26 m range noise of the 20-30 m
    # band lifts it to level 1 or 2 at most.
    config = DangerConfig(profile='paper')
    for kmh, warns in ((80, True), (50, False)):
        speed = kmh * ncap.KMH
        assert (stopping_distance_m(speed, config) > 2.0 * speed) == warns
        results = runs[f'lead car 2 s gap {kmh} km/h', 'paper']
        assert all((r.max_level >= 3) == warns for r in results), kmh


def test_paper_profile_cannot_warn_at_10_kmh_before_the_last_metres():
    # s(2.78 m/s) = 3.27 m: D = remap(3.27 - x, -10, 10, 0, 10) >= 7 needs x <= -0.7 m.
    speed = 10 * ncap.KMH
    config = DangerConfig(profile='paper')
    assert (stopping_distance_m(speed, config) + 10.0) / 20.0 * 10.0 < 7.0


def test_braking_snr_arithmetic():
    # CCRb 12 m: sigma = the white part of the range noise at 12 m: core 0.93 + 0.016 * 7
    # = 1.042 m (between the 0-10 and 10-20 m band middles), less the per-object part
    # 0.0592 * 12 = 0.711 m: sqrt(1.042^2 - 0.711^2) = 0.762 m; 6 frames in 0.6 s:
    # sqrt(sum t^4) = sqrt(0.2275) = 0.477 s^2; -6 m/s^2: 0.5 * 6 * 0.477 / 0.762 = 1.88.
    spec = ncap.ccrb(6.0, 12.0)
    white = NOISE.longitudinal_white_std_m(12.0)
    assert white == pytest.approx(math.sqrt(1.042 ** 2 - (0.05924 * 12.0) ** 2), rel=1e-3)
    assert braking_snr(spec, NOISE) == pytest.approx(0.5 * 6.0 * math.sqrt(0.2275) / white,
                                                     rel=1e-6)
    # The old quadratic law (all white): sigma(12 m) = 0.144 m.
    assert braking_snr(spec, NoiseModel()) == pytest.approx(
        0.5 * 6.0 * math.sqrt(0.2275) / 0.144, rel=1e-6)
    # 50 km/h lead at -6 m/s^2 from 30 m: impact 3.32 s after the onset, so a warning
    # 2.1 s before it must come within 1.22 s (12 frames).
    lead = ncap.braking_lead(50, 30.0, 6.0)
    assert latest_warning_after_onset_s(lead) == pytest.approx(3.318 - 2.1, abs=0.01)


def test_truth_ttc_is_range_over_closing_speed():
    scenario = ncap.ccrs(36).simulate()
    frame = scenario.frames[0]
    assert target_ttc_s(frame) == pytest.approx(frame.objects[0].longitudinal_m / 10.0)


def test_report_command_prints_one_table_per_profile(capsys, tmp_path):
    out = tmp_path / 'table.md'
    assert report_main(['--seeds', '1', '--out', str(out)]) == 0
    printed = capsys.readouterr().out
    assert 'Profile default:' in printed and 'Profile paper:' in printed
    assert printed.count('| CCRs 30 km/h') == 2 and 'safedrive-eval-ranging' in printed
    assert out.read_text().strip() == printed.strip()


# Non-collision runs that reached level 2 or EBA in earlier rounds (README: the seeds and
# their causes; beyond the 3 test seeds, so the suite above does not see them).
EARLIER_FALSE_ALARMS = {'creeping queue, 3 m, 5 km/h': (5, 14),
                        'parked car on kerb side (2.2 m) 30 km/h': (3, 6),
                        'parked row (2.5 m) 30 km/h': (4, 13)}


def test_earlier_false_alarm_runs_stay_at_level_1_at_most():
    specs = {spec.name: spec for spec in SPECS}
    for name, seeds in EARLIER_FALSE_ALARMS.items():
        results = run_suite([specs[name]], seeds, profiles=('default',), noise=NOISE)
        assert [r.max_level for r in results] == [min(r.max_level, 1) for r in results], name
