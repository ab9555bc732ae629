# SPDX-License-Identifier: Apache-2.0
"""ROS parameters the ROS way, in one line each: descriptions, ranges, read-only flags.

- declare(): a descriptor with the description, an optional (min, max) range
  (FloatingPointRange / IntegerRange, checked by rclpy on every set) and read_only=True
  unless the node applies run-time changes itself (`read_only=False` and an applier in
  guard()). A value of the wrong type or out of range raises NodeConfigurationError
  naming the parameter, so the node exits with one clear line.
- guard(): the set-parameters callback: a change to a parameter the node does not apply
  at run time is rejected with a reason (read-only ones rclpy already rejects).
- unknown_overrides(): `-p` names (and params-file entries) this node does not declare;
  node_main warns about them at start.
- describe(): what `<executable> --help` prints, recorded without starting DDS.
- file_section(): the parameters of one node in a params file keyed `/**:` (every node),
  or by the node's name or fully qualified name, as rcl matches them.
"""
import math
from pathlib import Path

from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
from rclpy.exceptions import ParameterException
from safedrive_common.node_main import NodeConfigurationError
import yaml

WILDCARD = '/**'
# Declared by rclpy itself, or by a publisher/subscription with qos_overriding_options.
BUILT_IN = ('use_sim_time', 'start_type_description_service')
QOS_OVERRIDES_PREFIX = 'qos_overrides.'
# Physical ranges from the unit a name carries (the project names its units): magnitudes
# (durations, rates, distances, sigmas, pixels, speeds, counts) are >= 0, shares and
# fractions lie in [0, 1], angles in [-pi, pi], danger values in [0, 10]. Offsets and
# negative defaults (sentinels such as -1 = off) get no inferred range.
MAGNITUDE_SUFFIXES = ('_s', '_ms', '_hz', '_m', '_m2', '_px', '_mps', '_mps2', '_radps',
                      '_radps2', '_sigma', '_chi2', '_factor', '_scale', '_penalty', '_cost')
SHARE_WORDS = ('_fraction', '_share')
INT_MAX = 2 ** 62


def inferred_range(name, default):
    """(min, max) that the unit in `name` implies for a number `default`, or None."""
    if isinstance(default, bool) or not isinstance(default, (int, float)) or default < 0:
        return None
    base = name.rsplit('.', 1)[-1]
    if 'offset' in base:
        return None
    if isinstance(default, int):
        return (0, INT_MAX)
    if any(word in base for word in SHARE_WORDS):
        return (0.0, 1.0) if default <= 1.0 else None
    if base.endswith('_danger'):
        return (0.0, 10.0) if default <= 10.0 else None
    if '_std' in base or base.endswith(MAGNITUDE_SUFFIXES):
        return (0.0, math.inf)
    if base.endswith('_rad'):
        return (-math.pi, math.pi)
    return None


def descriptor(default, description, read_only=True, value_range=None):
    """ParameterDescriptor with `description`, read_only and an optional (min, max)."""
    result = ParameterDescriptor(description=description, read_only=read_only)
    if value_range is not None:
        low, high = value_range
        if isinstance(default, bool) or not isinstance(default, (int, float)):
            raise TypeError(f'a range needs a number default, not {default!r}')
        if isinstance(default, int):
            result.integer_range = [IntegerRange(from_value=int(low), to_value=int(high))]
        else:
            result.floating_point_range = [
                FloatingPointRange(from_value=float(low), to_value=float(high))]
    return result


def declare(node, name, default, description, read_only=True, value_range=None):
    """Declare `name` (read-only unless the node applies changes) and return its value.

    value_range: (min, max); None = the range the name's unit implies (inferred_range).
    """
    if value_range is None:
        value_range = inferred_range(name, default)
    try:
        return node.declare_parameter(
            name, default, descriptor(default, description, read_only, value_range)).value
    except ParameterException as error:
        raise NodeConfigurationError(f'parameter {name}: {error}') from None


def declare_all(node, table):
    """Declare every (name, default, description[, (min, max)]) of `table`; {name: value}."""
    values = {}
    for name, default, text, *rest in table:
        values[name] = declare(node, name, default, text, value_range=rest[0] if rest else None)
    return values


def guard(node, appliers=None):
    """Add the set-parameters callback: `appliers` {name: fn(value)} apply a run-time change
    (fn raises ValueError to refuse it); a change to any other parameter is rejected."""
    appliers = dict(appliers or {})

    def on_set(parameters):
        for parameter in parameters:
            if parameter.name in appliers:
                continue
            if parameter.name in BUILT_IN or parameter.name.startswith(QOS_OVERRIDES_PREFIX):
                continue
            return SetParametersResult(
                successful=False,
                reason=f'{parameter.name} is read when the node starts and cannot change at '
                       f'run time; restart the node with -p {parameter.name}:=VALUE')
        for parameter in parameters:
            if parameter.name in appliers:
                try:
                    appliers[parameter.name](parameter.value)
                except ValueError as error:
                    return SetParametersResult(successful=False,
                                               reason=f'{parameter.name}: {error}')
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(on_set)
    node.parameter_guard = on_set
    return on_set


def unknown_overrides(node):
    """Names given to the node (-p, params files) that it never declared, sorted."""
    given = getattr(node, '_parameter_overrides', {}) or {}
    return sorted(name for name in given
                  if not node.has_parameter(name) and name not in BUILT_IN
                  and not name.startswith(QOS_OVERRIDES_PREFIX))


class _Listed(Exception):
    """The stand-in node reached its first publisher: every parameter is declared."""


def describe(node_factory):
    """[(name, default, ParameterDescriptor)] that `node_factory` declares, recorded on a
    stand-in (no rclpy.init, no DDS): Node.__init__ does nothing, declare_parameter records,
    and the first publisher, subscription, timer or service ends the recording."""
    from unittest import mock

    from rclpy.node import Node

    recorded = []

    class _Value:
        def __init__(self, value):
            self.value = value

    def declare_parameter(self, name, value=None, descriptor=None, ignore_override=False):
        recorded.append((name, value, descriptor or ParameterDescriptor()))
        return _Value(value)

    def stop(*_args, **_kwargs):
        raise _Listed()

    stubs = {name: stop for name in ('create_publisher', 'create_subscription',
                                     'create_timer', 'create_service', 'create_client')}
    with mock.patch.multiple(Node, __init__=lambda self, *a, **k: None,
                             declare_parameter=declare_parameter,
                             get_logger=mock.MagicMock(), get_clock=mock.MagicMock(),
                             **stubs):
        try:
            node_factory()
        except _Listed:
            pass
    return recorded


def help_text(program, node_factory):
    """`program --help`: usage and every parameter with type, default, range, read-only."""
    lines = [f'usage: {program} [--ros-args [-r __ns:=/NS] [-r __node:=NAME] '
             '[-p NAME:=VALUE ...] [--params-file FILE]]', '',
             'A ROS 2 node of safedrive. Parameters (params files: "/**:" or the node name, '
             'then "ros__parameters:"):']
    for name, default, desc in describe(node_factory):
        facts = [type(default).__name__, f'default {default!r}']
        for span in list(desc.floating_point_range) + list(desc.integer_range):
            facts.append(f'range [{span.from_value}, {span.to_value}]')
        facts.append('read-only' if desc.read_only else 'changeable at run time')
        lines.append(f'  {name} ({", ".join(facts)})')
        if desc.description:
            lines.append(f'      {desc.description}')
    return '\n'.join(lines)


def file_section(source, node_name):
    """{name: value} for node `node_name` in a ROS params file (path or parsed mapping):
    the `/**` section, then the node's own (`name`, `/name` or `/**/name`) on top, as rcl
    applies them. Raises ValueError naming the file when neither exists."""
    data = source if isinstance(source, dict) else \
        (yaml.safe_load(Path(source).read_text()) or {})
    found = False
    values = {}
    for key in (WILDCARD, node_name, f'/{node_name}', f'{WILDCARD}/{node_name}'):
        section = (data.get(key) or {}).get('ros__parameters') if isinstance(
            data.get(key), dict) else None
        if section is not None:
            found = True
            values.update(section)
    if not found:
        raise ValueError(f'{source if not isinstance(source, dict) else "params"}: no '
                         f'"{WILDCARD}:" nor "{node_name}:" section with ros__parameters')
    return values
