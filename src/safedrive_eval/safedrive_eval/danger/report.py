# SPDX-License-Identifier: Apache-2.0
"""safedrive-danger-scenarios: the scenario suite, one table per profile.

Every scenario runs with `--seeds` noise draws of the measured ranging noise model
(safedrive_common.scenarios.NoiseModel.measured(): per-band bias, robust sigma split into
a per-object and a per-frame part, heavy tail, of the held-out ranging errors; 5 % missed
detections, 4.3 m near limit), with `--noise label-boxes` issue 12's white label-box
errors, or with `--noise quadratic` the old 0.001 d^2 law; both profiles see the same
tracks. Per
scenario and profile the table gives the worst case over the seeds (median in brackets
where it helps) and whether the default profile's targets (targets.py) hold.
"""
import argparse
from collections import defaultdict
import math
from pathlib import Path
import statistics
import sys
import time

from safedrive_common.scenarios import NoiseModel
from safedrive_eval.danger.ncap import all_scenarios
from safedrive_eval.danger.suite import default_noise, run_suite
from safedrive_eval.danger.targets import braking_snr, latest_warning_after_onset_s, targets

COLUMNS = ('scenario', 'TTC@L1 s min (med)', 'L1 before impact s', 'TTC@L3 s', 'TTC@EBA s',
           'EBA runs', 'L>=2 runs', 'warnings', 'max lvl', 'timing s',
           'v_impact m/s -> with EBA', 'targets')


def _fmt(value, digits=2):
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return '-'
    if isinstance(value, float) and math.isinf(value):
        return 'inf'
    return f'{value:.{digits}f}'


def _worst(values, low=True):
    values = [v for v in values if not math.isnan(v)]
    if not values:
        return math.nan
    return min(values) if low else max(values)


def _median(values):
    values = [v for v in values if not math.isnan(v)]
    return statistics.median(values) if values else math.nan


def _timing(spec, runs, noise):
    if 'crossing_point_s' in spec.events:
        return f'lead {_fmt(_worst([r.lead_before_crossing_s for r in runs]))}'
    if 'brake_start_s' in spec.events:
        delay = _worst([r.delay_after_brake_s for r in runs], low=False)
        rise = _worst([r.level2_after_brake_s for r in runs], low=False)
        window = latest_warning_after_onset_s(spec)
        return (f'delay {_fmt(delay)}, L2 +{_fmt(rise)}, SNR {braking_snr(spec, noise):.1f} '
                f'in {window:.2f} s')
    return ''


def scenario_rows(spec, runs_by_profile, noise):
    """{profile: row}, {profile: [(target name, met)]} of one scenario."""
    rows, verdicts = {}, {}
    for profile, runs in runs_by_profile.items():
        first = [r.ttc_first_warning_s for r in runs]
        eba = sum(1 for r in runs if not math.isnan(r.eba_s))
        level2 = sum(1 for r in runs if r.max_level >= 2)
        checks = [(name, check(runs)) for name, check in targets(spec)]
        verdicts[profile] = checks
        verdict = ', '.join(f'{"PASS" if ok else "FAIL"} {name}' for name, ok in checks)
        impact = ''
        if runs[0].collision:
            impact = (f'{_fmt(runs[0].impact_speed_mps, 1)} -> '
                      f'{_fmt(_worst([r.impact_speed_with_eba_mps for r in runs], False), 1)}')
        rows[profile] = (
            spec.name, f'{_fmt(_worst(first))} ({_fmt(_median(first))})',
            _fmt(_worst([r.warning_before_impact_s for r in runs])),
            _fmt(_worst([r.ttc_level3_s for r in runs])),
            _fmt(_worst([r.ttc_eba_s for r in runs])), f'{eba}/{len(runs)}',
            f'{level2}/{len(runs)}', str(max(r.warnings for r in runs)),
            str(max(r.max_level for r in runs)), _timing(spec, runs, noise), impact,
            verdict or '(none)')
    return rows, verdicts


def format_table(columns, rows):
    widths = [max(len(str(c)), *(len(str(r[i])) for r in rows)) for i, c in enumerate(columns)]
    lines = ['| ' + ' | '.join(str(c).ljust(w) for c, w in zip(columns, widths)) + ' |',
             '|' + '|'.join('-' * (w + 2) for w in widths) + '|']
    lines += ['| ' + ' | '.join(str(v).ljust(w) for v, w in zip(row, widths)) + ' |'
              for row in rows]
    return '\n'.join(lines)


def build_report(seeds, profiles=('default', 'paper'), noise=None):
    """{profile: table text}, {profile: [missed target]}, {profile: danger core CPU ms
    per frame}."""
    noise = noise or default_noise()
    specs = all_scenarios()
    results = run_suite(specs, seeds, profiles, noise=noise)
    grouped = defaultdict(lambda: defaultdict(list))
    for result in results:
        grouped[result.scenario][result.profile].append(result)
    rows, failures = defaultdict(list), defaultdict(list)
    for spec in specs:
        spec_rows, verdicts = scenario_rows(spec, grouped[spec.name], noise)
        for profile, row in spec_rows.items():
            rows[profile].append(row)
        for profile, checks in verdicts.items():
            failures[profile] += [f'{spec.name}: {name}' for name, ok in checks if not ok]
    cpu_ms = {p: 1e3 * sum(r.danger_cpu_s for r in results if r.profile == p)
              / max(sum(r.frames for r in results if r.profile == p), 1) for p in profiles}
    return {p: format_table(COLUMNS, rows[p]) for p in profiles}, failures, cpu_ms


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--seeds', type=int, default=20, help='noise draws per scenario')
    parser.add_argument('--first-seed', type=int, default=0)
    parser.add_argument('--noise', choices=('measured', 'label-boxes', 'quadratic'),
                        default='measured',
                        help='ranging noise: the held-out ranging errors (default), issue '
                        "12's white label-box errors before its fixes, or the old 0.001 d^2 "
                        'law')
    parser.add_argument('--out', type=Path, help='also write the tables to this file (.md)')
    args = parser.parse_args(argv)
    started = time.monotonic()
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    noise = {'measured': default_noise, 'label-boxes': NoiseModel.label_boxes,
             'quadratic': NoiseModel}[args.noise]()
    tables, failures, cpu_ms = build_report(seeds, noise=noise)
    source = noise.source or 'sigma = 0.001 d^2, lateral 0.1-0.2 m'
    lines = [f'Danger scenario suite: {args.seeds} noise seeds per scenario, 10 Hz, '
             'truth -> ranging noise -> kalman tracker -> danger.',
             f'Noise: {args.noise} ({source}).',
             'TTC = range / closing speed of the target (truth) at that instant; "before '
             'impact" = impact time - first warning (truth, every acceleration); worst case '
             'over the seeds. timing: crossings: s from first warning to the crossing point; '
             'braking targets: s from brake onset to the first warning, to the first level '
             '>= 2, and the best-case braking SNR of ranging within the time the target leaves '
             'after the onset (targets.braking_snr; below 3 the target is out of reach).']
    for profile, table in tables.items():
        lines += ['', f'Profile {profile}:', '', table]
    lines.append('')
    for profile, failed in failures.items():
        lines.append(f'{profile}: {len(failed)} target(s) missed'
                     + ''.join(f'\n  - {f}' for f in failed))
    lines.append('Danger core CPU (time.process_time, this machine, tracker excluded): '
                 + ', '.join(f'{p} {ms:.3f} ms' for p, ms in
                             cpu_ms.items()) + ' per frame.')
    lines.append(f'({time.monotonic() - started:.1f} s)')
    text = '\n'.join(lines)
    print(text)
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(text + '\n')
    return 0


if __name__ == '__main__':
    sys.exit(main())
