# SPDX-License-Identifier: Apache-2.0
"""The graph file of safedrive-launch: which processes to start and how.

```yaml
processes:
  - name: detect                 # log prefix; for ROS nodes also the node name
    node: safedrive-detect       # a ROS node executable: gets --ros-args ...
    params: safedrive_detect/config/params.yaml   # <package>/<path in its share folder>
    parameters: {threads: 2}     # overrides, passed as -p name:=value
    remappings: {camera/image_raw: /kitti/image}  # passed as -r from:=to
    respawn: true                # start it again when it exits (ROS launch's respawn)
    respawn_delay: 1.0           # seconds to wait before that (default 0)
    respawn_max_retries: -1      # how many respawns at most; -1 (default): no limit
    nice: 10                     # lower its CPU priority by this much (0-19; default 0)
  - name: haptics_sim
    command: [safedrive-haptics-sim, --link, '${OUT}/haptics.pty']  # any other process
    ready_line: 'PTY'            # wait for this output line before starting the next
    required: false              # its exit does not stop the graph (default true)
```
`${NAME}` is replaced from the variables given to the launcher (--var NAME=VALUE), then
the file's own `variables:` defaults, then the environment. A required process that exits
for good (no respawn, or none left) stops the graph; see launcher.py for what the haptic
device shows meanwhile.
"""
from dataclasses import dataclass, field
import os
from pathlib import Path
import re
import shutil

from safedrive_common.paths import find_executable, package_share
import yaml


class GraphConfigError(ValueError):
    """A graph file that does not describe a runnable set of processes."""


@dataclass
class ProcessSpec:
    name: str
    argv: list
    ready_line: str = ''
    ready_timeout_s: float = 60.0
    required: bool = True
    extra_env: dict = field(default_factory=dict)
    respawn: bool = False
    respawn_delay_s: float = 0.0
    respawn_max_retries: int = -1
    nice: int = 0         # os.nice() increment in the child: only ever lower priority


def _substitute(text, variables):
    def replace(match):
        key = match.group(1)
        if key in variables:
            return str(variables[key])
        if key in os.environ:
            return os.environ[key]
        raise GraphConfigError(f'unknown variable ${{{key}}}')
    return re.sub(r'\$\{(\w+)\}', replace, str(text))


def _resolve_executable(name, where):
    # The venv's scripts, a colcon install's lib/<package>/ (ament index), then PATH.
    found = find_executable(name) or shutil.which(name)
    if not found:
        raise GraphConfigError(f'{where}: executable {name!r} not found')
    return str(found)


def _params_path(entry, where, variables):
    text = _substitute(entry, variables)
    path = Path(text)
    if not path.is_absolute() and not path.exists():
        package, _, rest = text.partition('/')
        try:
            path = package_share(package) / rest
        except FileNotFoundError as error:
            raise GraphConfigError(f'{where}: params {text!r}: {error}') from None
    if not path.is_file():
        raise GraphConfigError(f'{where}: params file {path} does not exist')
    return str(path)


def _ros_value(value):
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, (list, tuple)):
        return '[' + ','.join(_ros_value(v) for v in value) + ']'
    return str(value)


def process_spec(entry, index, variables):
    where = f'processes[{index}]'
    if not isinstance(entry, dict) or 'name' not in entry:
        raise GraphConfigError(f'{where}: expected a mapping with a "name"')
    name = str(entry['name'])
    where = f'{where} ({name})'
    if ('node' in entry) == ('command' in entry):
        raise GraphConfigError(f'{where}: give exactly one of "node" or "command"')
    if 'command' in entry:
        command = entry['command']
        if not isinstance(command, list) or not command:
            raise GraphConfigError(f'{where}: "command" must be a non-empty list')
        argv = [_substitute(part, variables) for part in command]
        argv[0] = _resolve_executable(argv[0], where)
    else:
        argv = [_resolve_executable(_substitute(entry['node'], variables), where),
                '--ros-args', '-r', f'__node:={name}']
        for params in ([entry['params']] if isinstance(entry.get('params'), str)
                       else entry.get('params') or []):
            argv += ['--params-file', _params_path(params, where, variables)]
        for key, value in (entry.get('parameters') or {}).items():
            if isinstance(value, str):
                value = _substitute(value, variables)
            argv += ['-p', f'{key}:={_ros_value(value)}']
        for source, target in (entry.get('remappings') or {}).items():
            argv += ['-r', f'{source}:={_substitute(target, variables)}']
    respawn = entry.get('respawn', False)
    delay = entry.get('respawn_delay', 0.0)
    retries = entry.get('respawn_max_retries', -1)
    if not isinstance(respawn, bool):
        raise GraphConfigError(f'{where}: respawn {respawn!r}: expected true or false')
    if isinstance(delay, bool) or not isinstance(delay, (int, float)) or not delay >= 0:
        raise GraphConfigError(f'{where}: respawn_delay {delay!r}: expected seconds >= 0')
    if isinstance(retries, bool) or not isinstance(retries, int) or retries < -1:
        raise GraphConfigError(f'{where}: respawn_max_retries {retries!r}: expected an '
                               'integer >= 0, or -1 for no limit')
    nice = entry.get('nice', 0)
    if isinstance(nice, bool) or not isinstance(nice, int) or not 0 <= nice <= 19:
        raise GraphConfigError(f'{where}: nice {nice!r}: expected an integer from 0 to 19 '
                               '(how much lower its CPU priority is)')
    return ProcessSpec(
        name=name, argv=argv, respawn=respawn, respawn_delay_s=float(delay),
        respawn_max_retries=retries, nice=nice,
        ready_line=_substitute(entry.get('ready_line', ''), variables),
        ready_timeout_s=float(entry.get('ready_timeout_s', 60.0)),
        required=bool(entry.get('required', True)),
        extra_env={k: _substitute(v, variables) for k, v in (entry.get('env') or {}).items()})


def load_graph(path, variables=None, only=None):
    """Parse a graph file into ProcessSpecs (in start order)."""
    path = Path(path)
    try:
        document = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as error:
        raise GraphConfigError(f'{path}: cannot read graph file: {error}') from None
    if not isinstance(document, dict) or not isinstance(document.get('processes'), list):
        raise GraphConfigError(f'{path}: expected a top-level "processes:" list')
    defaults = document.get('variables') or {}
    if not isinstance(defaults, dict):
        raise GraphConfigError(f'{path}: "variables" must be a mapping')
    variables = {**{k: str(v) for k, v in defaults.items()}, **(variables or {})}
    specs = [process_spec(entry, i, variables) for i, entry in enumerate(document['processes'])]
    if only:
        unknown = set(only) - {s.name for s in specs}
        if unknown:
            raise GraphConfigError(f'{path}: no process named {", ".join(sorted(unknown))}')
        specs = [s for s in specs if s.name in only]
    return specs
