# SPDX-License-Identifier: Apache-2.0
"""Parameters the ROS way: params files under `/**:`, ranges, read-only flags, unknown-name
warnings and `--help`, checked on real node processes where it matters."""
import math
from pathlib import Path
import shutil
import subprocess
from unittest import mock
import uuid

import pytest
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import GetParameters, SetParameters
from safedrive_common import node_main, params
from safedrive_common.paths import package_share
from safedrive_common.testing import ManagedProcess, RosPeer, venv_script

SRC = Path(__file__).resolve().parents[2]
NODE_EXECUTABLES = ('safedrive-detect', 'safedrive-ranging', 'safedrive-tracker',
                    'safedrive-danger', 'safedrive-haptics', 'safedrive-egomotion',
                    'safedrive-viz')
NOT_YET_WILDCARD = set()   # packages whose params file is still keyed by node name


def test_file_section_merges_wildcard_then_the_node_s_own(tmp_path):
    path = tmp_path / 'p.yaml'
    path.write_text('/**:\n  ros__parameters:\n    a: 1\n    b: 2\n'
                    'ranging:\n  ros__parameters:\n    b: 3\n'
                    '/other:\n  ros__parameters:\n    a: 9\n')
    assert params.file_section(path, 'ranging') == {'a': 1, 'b': 3}
    assert params.file_section(path, 'other') == {'a': 9, 'b': 2}
    assert params.file_section(path, 'tracker') == {'a': 1, 'b': 2}


def test_file_section_without_a_matching_section_names_the_file(tmp_path):
    path = tmp_path / 'p.yaml'
    path.write_text('tracker:\n  ros__parameters:\n    a: 1\n')
    with pytest.raises(ValueError, match='p.yaml.*ranging'):
        params.file_section(path, 'ranging')


def _params_files():
    for path in sorted(SRC.glob('*/config/params.yaml')):
        package = path.parts[-3]
        marks = [pytest.mark.xfail(strict=True, reason=f'{package}: keyed by node name '
                                   'until the lead switches it to /**')] \
            if package in NOT_YET_WILDCARD else []
        yield pytest.param(path, marks=marks, id=package)


@pytest.mark.parametrize('path', _params_files())
def test_shipped_params_files_apply_to_any_node_name(path):
    import yaml
    data = yaml.safe_load(path.read_text())
    assert list(data) == ['/**'], f'{path}: expected one "/**:" section, found {list(data)}'
    assert data['/**']['ros__parameters'], path


def test_guard_applies_what_it_can_and_rejects_the_rest_with_a_reason():
    import rclpy
    from rclpy.parameter import Parameter as RclpyParameter

    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        node = rclpy.create_node(f'guard_{uuid.uuid4().hex[:8]}', context=context)
        applied = []
        params.declare(node, 'gain', 1.0, 'applied at run time', read_only=False)
        params.declare(node, 'window_s', 2.0, 'not applied', read_only=False)
        params.declare(node, 'fixed_s', 2.0, 'read-only')

        def apply_gain(value):
            if value > 5.0:
                raise ValueError('at most 5')
            applied.append(value)
        params.guard(node, {'gain': apply_gain})
        results = node.set_parameters([RclpyParameter('gain', value=2.0),
                                       RclpyParameter('gain', value=9.0),
                                       RclpyParameter('window_s', value=3.0),
                                       RclpyParameter('fixed_s', value=3.0),
                                       RclpyParameter('window_s', value=-1.0)])
        assert [r.successful for r in results] == [True, False, False, False, False]
        assert applied == [2.0]
        assert 'at most 5' in results[1].reason
        assert 'cannot change at run time' in results[2].reason
        assert 'read-only' in results[3].reason
        assert node.get_parameter('window_s').value == 2.0
        node.destroy_node()
    finally:
        rclpy.shutdown(context=context)


@pytest.mark.parametrize('name, default, expected', [
    ('max_range_m', 80.0, (0.0, math.inf)), ('hold_ms', 500, (0, params.INT_MAX)),
    ('camera_pitch_rad', 0.0, (-math.pi, math.pi)),
    ('camera_pitch_std_rad', 0.01, (0.0, math.inf)),
    ('min_inlier_fraction', 0.4, (0.0, 1.0)), ('proximity_max_danger', 6.0, (0.0, 10.0)),
    ('vulnerability.Car', 1.0, None), ('camera_lateral_offset_m', 0.0, None),
    ('fallback_ego_speed_mps', -1.0, None), ('frame_id', 'base_link', None),
    ('estimate_pitch', True, None)])
def test_ranges_follow_the_unit_in_the_name(name, default, expected):
    assert params.inferred_range(name, default) == expected


def test_descriptor_carries_the_range_and_read_only_flag():
    d = params.descriptor(2.0, 'text', value_range=(0.0, 5.0))
    assert d.read_only and d.description == 'text'
    assert (d.floating_point_range[0].from_value, d.floating_point_range[0].to_value) == \
        (0.0, 5.0)
    d = params.descriptor(3, 'count', read_only=False, value_range=(0, 10))
    assert not d.read_only and d.integer_range[0].to_value == 10


def test_help_does_not_start_ros(capsys):
    class Factory:
        __name__ = 'Factory'

        def __call__(self):
            from rclpy.node import Node
            node = Node('never')
            params.declare(node, 'speed_mps', 3.0, 'a speed')
            node.create_publisher(None, 'x', 1)
            raise AssertionError('the stand-in must stop at the first publisher')

    with mock.patch('rclpy.init', side_effect=AssertionError('rclpy.init called')):
        assert node_main.run_node(Factory(), args=['prog', '--help']) == 0
    out = capsys.readouterr().out
    assert 'usage: prog' in out
    assert 'speed_mps (float, default 3.0, range [0.0, inf], read-only)' in out


def _console_scripts():
    """Every console script the packages' setup.py files declare."""
    import re
    return sorted(name for setup in SRC.glob('*/setup.py')
                  for name in re.findall(r"'(safedrive-[a-z0-9-]+) = ", setup.read_text()))


def _script(executable):
    path = Path(venv_script(executable))
    if not path.is_file():
        found = shutil.which(executable)
        if found is None:
            pytest.skip(f'{executable} is not installed here')
        path = Path(found)
    return path


@pytest.mark.parametrize('executable', NODE_EXECUTABLES)
def test_help_of_every_node_executable(executable):
    result = subprocess.run([str(_script(executable)), '--help'], capture_output=True,
                            text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith(f'usage: {executable}'), result.stdout[:200]
    assert result.stdout.count('read-only') >= 3, result.stdout


def test_every_console_script_has_help():
    scripts = _console_scripts()
    assert scripts, f'no console scripts found in {SRC}/*/setup.py'
    for executable in scripts:
        result = subprocess.run([str(_script(executable)), '--help'], capture_output=True,
                                text=True, timeout=120)
        assert result.returncode == 0, f'{executable} --help: {result.stderr[-2000:]}'
        assert 'usage' in result.stdout.lower(), f'{executable} --help: {result.stdout[:300]}'


class ParameterPeer(RosPeer):
    def call(self, service_type, name, request):
        client = self.node.create_client(service_type, name)
        self.wait_until(lambda: client.service_is_ready(), f'service {name}')
        future = client.call_async(request)
        return self.wait_until(lambda: future.result() if future.done() else None,
                               f'answer of {name}')


@pytest.fixture
def ranging_with_a_file_under_a_namespace(tmp_path):
    pytest.importorskip('safedrive_ranging')
    shipped = package_share('safedrive_ranging') / 'config' / 'params.yaml'
    text = shipped.read_text()
    assert '    max_range_m: 80.0\n' in text
    changed = tmp_path / 'params.yaml'
    changed.write_text(text.replace('    max_range_m: 80.0\n', '    max_range_m: 61.5\n'))
    namespace = f'/car_{uuid.uuid4().hex[:8]}'
    args = [venv_script('safedrive-ranging'), '--ros-args', '-r',
            f'__ns:={namespace}', '--params-file', str(changed), '-p', 'unknown_name:=1']
    with ManagedProcess(args, name='ranging') as process:
        process.wait_for_line('unknown parameter', timeout=60)
        yield process, f'{namespace}/ranging'


def test_node_under_a_namespace_applies_the_file_warns_and_refuses_fixed_changes(
        ranging_with_a_file_under_a_namespace):
    process, node = ranging_with_a_file_under_a_namespace
    assert "unknown parameter 'unknown_name'" in process.output()
    peer = ParameterPeer(f'param_peer_{uuid.uuid4().hex[:8]}')
    try:
        got = peer.call(GetParameters, f'{node}/get_parameters',
                        GetParameters.Request(names=['max_range_m', 'method']))
        assert [v.double_value for v in got.values[:1]] == [61.5], \
            'the /** params file did not apply under -r __ns:='
        assert got.values[1].string_value == 'fused'
        value = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=-12345.0)
        answer = peer.call(SetParameters, f'{node}/set_parameters', SetParameters.Request(
            parameters=[Parameter(name='max_range_m', value=value)]))
        assert not answer.results[0].successful
        assert 'read-only' in answer.results[0].reason, answer.results[0].reason
        got = peer.call(GetParameters, f'{node}/get_parameters',
                        GetParameters.Request(names=['max_range_m']))
        assert got.values[0].double_value == 61.5
    finally:
        peer.close()
    assert process.process.poll() is None, process.output()
