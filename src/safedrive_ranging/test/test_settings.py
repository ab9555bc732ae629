# SPDX-License-Identifier: Apache-2.0
"""The parameter table, the shipped params.yaml and their checks."""
import pytest

from safedrive_ranging.camera_model import CameraMount
from safedrive_ranging.ranging import RangingConfig
from safedrive_ranging.settings import DEFAULTS, from_values, load_params_file


def test_shipped_params_file_matches_the_code_defaults():
    values = load_params_file()
    assert set(values) == set(DEFAULTS)
    mount, config = from_values(values)
    assert mount == CameraMount()
    assert config == RangingConfig()


def test_values_become_mount_and_config():
    mount, config = from_values({'camera_height_m': 1.2, 'camera_pitch_rad': 0.01,
                                 'method': 'road_plane', 'max_range_m': 60})
    assert (mount.camera_height_m, mount.pitch_rad) == (1.2, 0.01)
    assert (config.method, config.max_range_m) == ('road_plane', 60.0)


@pytest.mark.parametrize('values, name', [
    ({'camera_height_m': 0.0}, 'camera_height_m'),
    ({'camera_height_m': 'high'}, 'camera_height_m'),
    ({'method': 'guess'}, 'method'),
    ({'box_edge_std_px': -2.0}, 'box_edge_std_px'),
    ({'camera_hieght_m': 1.0}, 'camera_hieght_m'),
])
def test_bad_values_name_the_parameter(values, name):
    with pytest.raises(ValueError, match=name):
        from_values(values)
