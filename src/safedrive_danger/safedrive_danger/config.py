# SPDX-License-Identifier: Apache-2.0
"""All constants of the danger evaluation, with descriptions (ROS parameters of the node).

One flat dataclass: each field is a parameter of the same name; `description` and `source`
metadata feed the node's parameter descriptors and the README. The class vulnerability is a
dict; the node declares it as `vulnerability.<Class>` parameters.
"""
from dataclasses import dataclass, field, fields
import math

from safedrive_common.scenarios import HALF_WIDTH_M

PROFILES = ('default', 'paper')

PAPER = 'Starna & Guercio (paper)'


def _param(default, description, source):
    factory = (lambda: list(default)) if isinstance(default, list) else None
    metadata = {'description': description, 'source': source}
    if factory is not None:
        return field(default_factory=factory, metadata=metadata)
    return field(default=default, metadata=metadata)


@dataclass
class DangerConfig:
    profile: str = _param(
        'default', 'danger profile: "default" (TTC, required deceleration, hysteresis) or '
        '"paper" (the paper\'s stopping-distance method, exactly)', 'this project')

    # Zones and weights: both profiles.
    danger_zone_half_width_m: float = _param(
        2.0, 'abs(lateral) below this [m]: danger zone (the ego path)', PAPER)
    attention_zone_half_width_m: float = _param(
        5.0, 'abs(lateral) below this [m]: attention zone', PAPER)
    safe_zone_half_width_m: float = _param(
        10.0, 'abs(lateral) below this [m]: safe zone; beyond it objects are ignored', PAPER)
    zone_coefficient_danger: float = _param(1.0, 'D weight in the danger zone', PAPER)
    zone_coefficient_attention: float = _param(0.8, 'D weight in the attention zone', PAPER)
    zone_coefficient_safe: float = _param(0.5, 'D weight in the safe zone', PAPER)
    vulnerability: dict = field(
        default_factory=lambda: {'Car': 1.0, 'Van': 1.0, 'Truck': 0.8, 'Tram': 0.9,
                                 'Misc': 1.0, 'Pedestrian': 1.5, 'Cyclist': 1.5},
        metadata={'description': 'class vulnerability: paper multiplies D by it; default '
                  'divides the time to collision by it', 'source': PAPER})
    unknown_class_vulnerability: float = _param(
        1.0, 'vulnerability of a class not in the vulnerability table', 'this project')

    # Paper constants.
    reaction_time_s: float = _param(
        1.0, 'driver reaction time [s] (paper: stopping distance; default: required '
        'deceleration of the warning levels)', PAPER)
    friction_coefficient: float = _param(0.8, 'tyre-road friction mu (dry asphalt)', PAPER)
    gravity_mps2: float = _param(9.81, 'gravity g [m/s^2]', PAPER)
    stopping_margin_m: float = _param(
        10.0, 'paper danger zone: D = remap(s - x, -m, m, 0, 10)', PAPER)
    attention_distance_range_m: list = _param(
        [0.0, 50.0], 'attention zone: D = 10 - remap(e, a, b, 0, 10) for e = distance [m]',
        PAPER)
    safe_distance_range_m: list = _param(
        [5.0, 50.0], 'safe zone: D = 10 - remap(e, a, b, 0, 10) [m]', PAPER)
    crossing_horizon_s: float = _param(
        3.0, 'intersection criterion only for lateral crossing times below this [s]', PAPER)
    crossing_tolerance_s: float = _param(
        1.0, 'intersection criterion: abs(crossing time - ego arrival time) below this [s]',
        PAPER)

    paper_inclusive_zone_edges: bool = _param(
        True, 'paper: a zone includes its outer edge (abs(lateral) <= 2 m is the danger zone)',
        "authors' code (the notebook)")
    paper_round_danger: bool = _param(
        True, 'paper: D is rounded to 0.1 before its level is chosen',
        "authors' code (the notebook)")
    paper_max_longitudinal_m: float = _param(
        50.0, 'paper: objects farther ahead than this [m] are ignored',
        "authors' code (their pipeline)")

    # Default profile only.
    use_tentative_tracks: bool = _param(
        False, 'default profile: also evaluate tracks the tracker has not confirmed yet '
        '(the paper profile evaluates every track, as the paper had no track states)',
        'this project')
    ttc_levels_s: list = _param(
        [3.0, 2.2, 1.6, 1.0], 'default: time to impact [s] (at the confidence of the level) at '
        'which D reaches 7, 8, 9, 10 (levels 1, 2, 3, EBA); decreasing', 'NHTSA FCW test '
        '(warning at TTC >= 2.1 s) plus tracker lag; scenario suite (README)')
    ttc_no_danger_s: float = _param(
        6.0, 'default: time to collision [s] from which the time criterion gives D = 0',
        'this project')
    warning_deceleration_levels_mps2: list = _param(
        [3.4, 5.0, 6.5], 'default: deceleration [m/s^2] the ego needs after the reaction '
        'time at which D reaches 7, 8, 9 (levels 1-3); increasing',
        'AASHTO Green Book (3.4 m/s^2: comfortable braking of most drivers)')
    deceleration_no_danger_mps2: float = _param(
        1.0, 'default: required deceleration [m/s^2] below which it adds no danger',
        'this project')
    time_min_deceleration_mps2: float = _param(
        1.0, 'default: the time score counts only when the driver, braking after '
        'reaction_time_s, needs at least this deceleration [m/s^2] (at the confidence '
        'of the level) to avoid the impact: a short time to impact that gentle braking solves '
        '(a queue, a stop-and-go lead a few metres ahead) is no warning; 0 disables',
        'this project: Euro NCAP CCRm 30 km/h (closing 2.8 m/s) asks for a warning at TTC '
        '2.1 s, where 1.26 m/s^2 avoids; KITTI 0052 (README)')
    eba_deceleration_mps2: float = _param(
        6.0, 'default: EBA (D = 10) when braking after brake_latency_s needs this '
        'deceleration [m/s^2]', 'this project: below mu*g = 7.85 m/s^2 of the paper')
    brake_latency_s: float = _param(
        0.3, 'default: time [s] from an EBA request to full braking', 'this project')
    significance_sigma: float = _param(
        1.0, 'default: a closing speed or closing acceleration counts only when larger than '
        'this many sigma of its own estimate (one-sided test)', 'this project: one-sided '
        '84 %; 1.5 delayed the braking-lead warnings by up to 0.5 s in the suite')
    level_confidence_sigma: list = _param(
        [0.0, 1.5, 1.75, 2.0], 'default: levels 1, 2, 3 and EBA are given only when the '
        'danger holds with this many sigma of every estimate against it (gap, closing '
        'speed, acceleration, lateral position); non-decreasing', 'this project: one-sided '
        '50, 93, 96, 97.7 %; scenario suite, measured noise (README)')
    acceleration_window_s: float = _param(
        1.0, 'default: closing acceleration = change of the tracked closing speed over this '
        'window [s], its sigma from the velocity sigma of the track at both ends',
        'this project')
    range_fit_window_s: float = _param(
        1.5, 'default: closing speed and acceleration are also fitted to the ranges measured '
        'over this window [s] (each with its reported sigma); the estimate with the smaller '
        'sigma is used', 'this project')
    onset_window_s: float = _param(
        3.0, 'default: a braking onset is searched in the ranges of this window [s] (a matched '
        'filter: constant speed, then constant deceleration from the onset); 0 disables',
        'this project: scenario suite (synthetic), README')
    onset_sigma: float = _param(
        3.5, 'default: the onset fit counts only when its deceleration exceeds this many '
        'sigma (the search over onsets finds about 2.5 sigma by chance on a steady lead)',
        'this project: scenario suite (synthetic), README')
    range_fit_min_noise_share: float = _param(
        0.5, 'default: the onset fit scales the reported range variance by its own reduced '
        'chi^2 (the per-frame part; a per-object bias goes into the intercept), at least by '
        'this share; 1 disables', 'this project: scenario suite (synthetic), README')
    acceleration_noise_floor_mps2: float = _param(
        0.2, 'default: lowest sigma assumed for the closing acceleration [m/s^2]',
        'this project')
    acceleration_limit_mps2: float = _param(
        10.0, 'default: estimated relative acceleration is clamped to +-this [m/s^2]',
        'this project')
    ego_width_m: float = _param(
        1.82, 'default: width of the ego car [m] (in-path test)',
        'VW Passat B6 (the KITTI car): 1.82 m')
    class_width_m: dict = field(
        default_factory=lambda: {cls: 2.0 * half for cls, half in HALF_WIDTH_M.items()},
        metadata={'description': 'default: object width by class when the track has none '
                  '[m] (in-path test)', 'source': 'typical widths of the class '
                  '(safedrive_common.scenarios.HALF_WIDTH_M)'})
    unknown_class_width_m: float = _param(
        1.8, 'default: width of a class not in the width table [m]', 'a car')
    min_closing_speed_mps: float = _param(
        1.0, 'default: levels 2, 3 and EBA need a predicted impact speed (at their '
        'confidence, at most the ego speed) of at least this [m/s]; slower: level 1 at most',
        'this project: 3.6 km/h, a parking bump')
    standstill_speed_mps: float = _param(
        0.5, 'default: at or below this ego speed [m/s] nothing is above level 1 (no EBA): '
        'a standing car has nothing left to brake', 'this project (odometry noise at a '
        'standstill: 0.2 m/s on KITTI 0052)')
    close_pass_clearance_m: float = _param(
        1.5, 'default: a pedestrian or cyclist passed with less lateral clearance [m] is a '
        'level-1 warning (never more)', 'StVO 5(4) (Germany): 1.5 m when passing cyclists '
        'and pedestrians in town')
    max_velocity_std_mps: float = _param(
        5.0, 'default: a track whose longitudinal velocity is less certain than this '
        '(1-sigma) [m/s] gets no time or deceleration criterion yet (a new track)',
        'this project')
    headway_warning_s: float = _param(
        1.0, 'default: a car ahead in the path closer than this time gap (distance / ego '
        'speed) [s] is a level-1 warning (tailgating; never more than level 1); 0 disables',
        'half the two-second rule of the UK Highway Code (rule 126)')
    headway_min_speed_mps: float = _param(
        8.33, 'default: no headway warning below this ego speed [m/s] (queues)',
        'this project (30 km/h)')
    crossing_min_lateral_speed_mps: float = _param(
        0.5, 'default: slower lateral motion [m/s] is not taken as crossing',
        'this project')
    # 3, not 2: on KITTI 0052 a parked truck's contact point drifted toward the path as the
    # ego approached (a ranging artefact of a near, large box); its lateral speed was 2.4
    # sigma and the intersection criterion gave level 2 (README, real data).
    crossing_significance_sigma: float = _param(
        3.0, 'default: lateral speed counts as crossing only beyond this many standard '
        'deviations of the tracker estimate', 'this project: 3 sigma (one-sided 0.13 %); '
        'KITTI 0052 replay (README)')
    crossing_min_track_age_frames: int = _param(
        10, 'default: the intersection criterion needs a track at least this many frames '
        'old (its lateral velocity must rest on more than the first few detections)',
        'this project: 1 s at 10 Hz; KITTI 0052 replay (README)')
    crossing_persistence_frames: int = _param(
        3, 'default: a lateral speed predicts a crossing only after it was significant in '
        'this many consecutive frames (one test per frame: chance 3-sigma hits)',
        'this project: scenario suite (a passed cyclist read as crossing in 1 of 20 runs)')
    proximity_max_danger: float = _param(
        6.0, 'default: highest D from distance alone (below level 1 minus the hysteresis: '
        'being near is no haptic warning unless a collision is predicted)', 'this project')
    min_on_time_s: float = _param(
        0.5, 'default: a raised haptic level is held at least this long [s]',
        'this project')
    hysteresis_danger: float = _param(
        0.5, 'default: a level drops only when D is this much below its threshold',
        'this project')

    def vulnerability_of(self, class_name):
        return float(self.vulnerability.get(class_name, self.unknown_class_vulnerability))

    def class_width_of(self, class_name):
        return float(self.class_width_m.get(class_name, self.unknown_class_width_m))

    @property
    def paper(self):
        return self.profile == 'paper'

    def validate(self):
        """Raise ValueError naming the first parameter that does not make sense."""
        def require(ok, name, expected):
            if not ok:
                raise ValueError(f'parameter {name}={getattr(self, name, None)!r}: '
                                 f'expected {expected}')

        require(self.profile in PROFILES, 'profile', f'one of {PROFILES}')
        require(0.0 < self.danger_zone_half_width_m < self.attention_zone_half_width_m
                < self.safe_zone_half_width_m, 'danger_zone_half_width_m',
                '0 < danger < attention < safe zone half widths')
        for spec in fields(self):
            value = getattr(self, spec.name)
            if isinstance(value, float):
                require(math.isfinite(value) and value >= 0.0, spec.name,
                        'a finite number >= 0')
        for name, value in self.vulnerability.items():
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f'parameter vulnerability.{name}={value!r}: expected > 0')
        require(self.friction_coefficient > 0.0 and self.gravity_mps2 > 0.0,
                'friction_coefficient', 'friction_coefficient and gravity_mps2 > 0')
        require(self.stopping_margin_m > 0.0, 'stopping_margin_m', '> 0')
        for name in ('attention_distance_range_m', 'safe_distance_range_m'):
            value = getattr(self, name)
            require(len(value) == 2 and value[0] < value[1], name, '[near, far], near < far')
        ttc = self.ttc_levels_s
        require(len(ttc) == 4 and all(a > b > 0.0 for a, b in zip(ttc, ttc[1:])),
                'ttc_levels_s', '4 decreasing times > 0 (levels 1, 2, 3, EBA)')
        require(self.ttc_no_danger_s > ttc[0], 'ttc_no_danger_s', '> ttc_levels_s[0]')
        decel = self.warning_deceleration_levels_mps2
        require(len(decel) == 3 and all(a < b for a, b in zip(decel, decel[1:])),
                'warning_deceleration_levels_mps2', '3 increasing decelerations')
        require(0.0 < self.deceleration_no_danger_mps2 < decel[0],
                'deceleration_no_danger_mps2', 'between 0 and the level-1 deceleration')
        require(self.eba_deceleration_mps2 > 0.0, 'eba_deceleration_mps2', '> 0')
        require(self.acceleration_window_s > 0.0, 'acceleration_window_s', '> 0')
        require(self.range_fit_window_s > 0.0, 'range_fit_window_s', '> 0')
        require(self.onset_window_s >= 0.0, 'onset_window_s', '>= 0')
        require(self.onset_sigma > 0.0, 'onset_sigma', '> 0')
        require(0.0 < self.range_fit_min_noise_share <= 1.0, 'range_fit_min_noise_share',
                'in (0, 1]')
        sigma = self.level_confidence_sigma
        require(len(sigma) == 4 and all(0.0 <= a <= b for a, b in zip(sigma, sigma[1:])),
                'level_confidence_sigma', '4 non-decreasing values >= 0 (levels 1-3, EBA)')
        require(self.ego_width_m > 0.0, 'ego_width_m', '> 0')
        for name, value in self.class_width_m.items():
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f'parameter class_width_m.{name}={value!r}: expected > 0')
        require(self.max_velocity_std_mps > 0.0, 'max_velocity_std_mps', '> 0')
        require(isinstance(self.crossing_persistence_frames, int)
                and self.crossing_persistence_frames >= 1, 'crossing_persistence_frames',
                'an integer >= 1')
        require(isinstance(self.crossing_min_track_age_frames, int)
                and self.crossing_min_track_age_frames >= 0, 'crossing_min_track_age_frames',
                'an integer >= 0')
        # A capped proximity score must let a level 1 drop again (see hysteresis.py).
        require(self.proximity_max_danger + self.hysteresis_danger < 7.0,
                'proximity_max_danger', 'proximity_max_danger + hysteresis_danger < 7')
        return self


# Dict parameters: the node declares them as `<name>.<Class>`.
DICT_PARAMETERS = ('vulnerability', 'class_width_m')


# Parameters of the node around the core (input freshness), not of the evaluation.
NODE_PARAMETERS = (
    ('max_ego_speed_age_s', 0.5, 'ego speed stamped farther than this from the tracks '
     'stamp is not used: the frame is evaluated without it [s] (data clock, see README)'),
    ('max_ego_speed_mps', 70.0, 'ego speeds above this (or not finite) are rejected as '
     'implausible [m/s] (252 km/h: above the top speed of a VW Passat B6)'),
    ('max_tracks_delay_s', 1.0, 'tracks stamped more than this behind (or ahead of) the node '
     'clock make the output invalid [s] (use_sim_time for replays; see README)'),
    ('node_clock_check', 'strict', '"strict": always judge tracks against the node clock '
     '(replays need use_sim_time and the player\'s /clock); "auto": not when the two clocks '
     'are more than replay_clock_offset_s apart (noted in skipped_criteria); "off": never'),
    ('replay_clock_offset_s', 86400.0, 'auto node_clock_check: data and node clock this far '
     'apart [s] are taken as a replay without use_sim_time'),
    ('frame_id', 'base_link', 'header.frame_id of danger (the frame of its positions)'),
    ('tracks_timeout_s', 0.5, 'no tracks for this long (steady clock) -> invalid danger '
     'published [s]'),
    ('fallback_ego_speed_mps', -1.0, 'TESTS ONLY: ego speed used when vehicle/twist is '
     'missing or stale; < 0 disables (then such frames are evaluated without it)'),
)


def parameter_fields():
    """(name, default, description, source) of every scalar or list parameter."""
    result = []
    defaults = DangerConfig()
    for spec in fields(DangerConfig):
        if spec.name in DICT_PARAMETERS:
            continue
        result.append((spec.name, getattr(defaults, spec.name), spec.metadata['description'],
                       spec.metadata['source']))
    return result


def _yaml_value(value):
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, str):
        return f"'{value}'"
    if isinstance(value, list):
        return '[' + ', '.join(_yaml_value(v) for v in value) + ']'
    return repr(value)


def params_yaml():
    """Text of config/params.yaml: every default (`python -m safedrive_danger.config`)."""
    lines = ['# safedrive-danger parameters: the defaults of safedrive_danger.config',
             '# (regenerate: python -m safedrive_danger.config > config/params.yaml).',
             '# Descriptions and sources: README.md.', '/**:', '  ros__parameters:']
    lines += [f'    {name}: {_yaml_value(default)}' for name, default, _, _ in
              parameter_fields()]
    for name in DICT_PARAMETERS:
        lines.append(f'    {name}:')
        table = getattr(DangerConfig(), name)
        lines += [f'      {cls}: {value}' for cls, value in table.items()]
    lines += [f'    {name}: {_yaml_value(default)}' for name, default, _ in NODE_PARAMETERS]
    return '\n'.join(lines) + '\n'


if __name__ == '__main__':
    print(params_yaml(), end='')
