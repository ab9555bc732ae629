# SPDX-License-Identifier: Apache-2.0
"""The default profile's targets (issues 6 and 14), checked on a scenario's runs.

TTC = range / closing speed of the target at that instant (truth); time to impact = the
truth's impact time minus the warning time (every acceleration included). All runs (noise
seeds) of a scenario must meet its targets; a run without the warning fails it.
"""
import math

from safedrive_eval.danger.ncap import KMH, NON_COLLISION_GROUPS

NHTSA_FCW_TTC_S = 2.1          # CCRs / CCRm at ego >= 30 km/h: first warning at TTC >= this
CCRB_MAX_DELAY_S = 0.6         # first warning no later than this after the target brakes
CROSSING_MIN_LEAD_S = 1.5      # first warning this long before the ego reaches the crossing
BRAKING_LEAD_MIN_WARNING_S = 2.1   # braking lead: first warning this long before impact
COLLISION_GROUPS = ('CCRs', 'CCRm', 'CCRb', 'NHTSA', 'braking lead', 'pedestrian', 'cyclist')
# Times are sums of 0.1 s frame steps: a warning exactly at a target reads 1.4999999999999996.
EPS_S = 1e-9


def _all(runs, predicate):
    return all(predicate(r) for r in runs)


def _at_least(field, limit_s):
    """check(runs): every run's `field` reaches limit_s (frame-grid rounding allowed)."""
    return lambda runs: _all(runs, lambda r: getattr(r, field) >= limit_s - EPS_S)


def _at_most(field, limit_s):
    return lambda runs: _all(runs, lambda r: getattr(r, field) <= limit_s + EPS_S)


def targets(spec):
    """[(name, check(runs) -> bool)] that apply to the scenario of `spec`."""
    checks = []
    if spec.group in ('CCRs', 'CCRm') and spec.ego_speed_mps >= 30.0 * KMH - 1e-9:
        checks.append((f'first warning at TTC >= {NHTSA_FCW_TTC_S} s',
                       _at_least('ttc_first_warning_s', NHTSA_FCW_TTC_S)))
    if spec.group == 'CCRb':
        checks.append((f'first warning <= {CCRB_MAX_DELAY_S} s after braking',
                       _at_most('delay_after_brake_s', CCRB_MAX_DELAY_S)))
    if 'nhtsa_ttc_s' in spec.events:
        ttc = spec.events['nhtsa_ttc_s']
        checks.append((f'first warning at TTC >= {ttc} s',
                       _at_least('ttc_first_warning_s', ttc)))
    lead_s = warning_lead_target_s(spec)
    if lead_s is not None:
        checks.append((f'first warning >= {lead_s} s before impact',
                       _at_least('warning_before_impact_s', lead_s)))
    if spec.group in ('pedestrian', 'cyclist'):
        checks.append((f'first warning >= {CROSSING_MIN_LEAD_S} s before crossing point',
                       _at_least('lead_before_crossing_s', CROSSING_MIN_LEAD_S)))
    if spec.group in COLLISION_GROUPS:
        checks.append(('EBA before impact',
                       lambda runs: _all(runs, lambda r: r.eba_s < r.impact_s)))
    if spec.group in NON_COLLISION_GROUPS:
        checks.append(('no EBA, nothing above level 1',
                       lambda runs: _all(runs, lambda r: r.max_level <= 1)))
    return checks


def warning_lead_target_s(spec):
    """Braking targets judged before impact: the lead time [s] the warning must have."""
    if 'nhtsa_impact_s' in spec.events:
        return spec.events['nhtsa_impact_s']
    return BRAKING_LEAD_MIN_WARNING_S if spec.group == 'braking lead' else None


def latest_warning_after_onset_s(spec):
    """How long after the brake onset a warning can come and still meet its lead target.

    Impact time (truth, non-reacting ego) minus the target lead minus the onset; for CCRb
    its own 0.6 s.
    """
    lead_s = warning_lead_target_s(spec)
    if lead_s is None:
        return CCRB_MAX_DELAY_S
    impact_s = spec.simulate().events.get('impact_s', math.nan)
    return impact_s - lead_s - spec.events['brake_start_s']


def braking_snr(spec, noise, window_s=None, rate_hz=10.0):
    """How well ranging alone can see a braking target within `window_s` of the onset.

    `window_s` None: latest_warning_after_onset_s (the time the target leaves).
    The braking moves the target 0.5 a t^2 away from its constant-speed path; the best
    test (a matched filter that even knows the onset time) over the frames in the window
    has a signal-to-noise ratio of 0.5 a sqrt(sum t_k^4) / sigma(d), with sigma(d) the
    per-frame (white) range noise at the headway d: a per-object bias, constant over the
    run, moves the path before and after the onset alike and hides nothing (tails are
    rejected as outliers). Below about 3 no detector separates braking from noise without
    also firing on a steady lead car.
    """
    if window_s is None:
        window_s = latest_warning_after_onset_s(spec)
    target = spec.actors[0]
    deceleration = -min(a for _, a in target.x.accelerations)
    headway = target.x.position_m
    times = [k / rate_hz for k in range(1, int(round(window_s * rate_hz)) + 1)]
    if not times:
        return 0.0
    signal = 0.5 * deceleration * math.sqrt(sum(t ** 4 for t in times))
    return signal / float(noise.longitudinal_white_std_m(headway))
