# SPDX-License-Identifier: Apache-2.0
"""config/params.yaml holds exactly the core's defaults (one source of truth)."""
from pathlib import Path

from safedrive_common.params import file_section
from safedrive_danger.config import (DangerConfig, NODE_PARAMETERS, parameter_fields,
                                     params_yaml)

PARAMS = Path(__file__).resolve().parents[1] / 'config' / 'params.yaml'


def test_params_yaml_is_the_generated_defaults():
    assert PARAMS.read_text() == params_yaml(), \
        'regenerate: python -m safedrive_danger.config > config/params.yaml'


def test_params_yaml_parses_to_the_defaults():
    values = file_section(PARAMS, 'danger')
    for name, default, _, _ in parameter_fields():
        assert values.pop(name) == default, name
    assert values.pop('vulnerability') == DangerConfig().vulnerability
    assert values.pop('class_width_m') == DangerConfig().class_width_m
    assert values == {name: default for name, default, _ in NODE_PARAMETERS}
    assert values['fallback_ego_speed_mps'] < 0       # never shipped enabled
