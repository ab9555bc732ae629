# SPDX-License-Identifier: Apache-2.0
"""safedrive-launch supervises real processes: prefixes, ready lines, exits, Ctrl-C."""
import json
import os
from pathlib import Path
import signal
import subprocess
import sys
import textwrap
import time

import pytest
from safedrive_bringup.graph_config import GraphConfigError, load_graph, ProcessSpec
from safedrive_bringup.launcher import Launcher
from safedrive_common.testing import ManagedProcess, venv_script

PACKAGE = Path(__file__).resolve().parents[1]

SLEEPER = 'import signal, sys, time; print("ready", flush=True); time.sleep(60)'


def write_graph(tmp_path, body):
    path = tmp_path / 'graph.yaml'
    path.write_text(textwrap.dedent(body))
    return path


def py(code):
    return json.dumps([sys.executable, '-c', code])  # JSON is valid YAML


def test_shipped_graph_resolves_every_node_and_params_file():
    specs = load_graph(PACKAGE / 'config' / 'graph.yaml', {'HAPTICS_PORT': '/tmp/x'})
    names = [s.name for s in specs]
    assert names[:5] == ['detect', 'ranging', 'tracker', 'danger', 'haptics'], names
    for index, spec in enumerate(specs):
        assert Path(spec.argv[0]).is_file(), spec.argv[0]
        assert f'__node:={spec.name}' in spec.argv
        if index < 5 or '--params-file' in spec.argv:
            params = spec.argv[spec.argv.index('--params-file') + 1]
            assert Path(params).is_file(), params
    for spec in specs[:5]:     # the safety chain comes back after a crash
        assert spec.respawn and spec.respawn_delay_s > 0, spec.name
    assert 'port:=/tmp/x' in specs[4].argv


def test_bad_graph_files_name_the_problem(tmp_path):
    with pytest.raises(GraphConfigError, match='processes'):
        load_graph(write_graph(tmp_path, 'nodes: []\n'))
    with pytest.raises(GraphConfigError, match=r'unknown variable \$\{NOPE\}'):
        load_graph(write_graph(tmp_path, 'processes:\n  - {name: a, command: ["${NOPE}"]}\n'))
    with pytest.raises(GraphConfigError, match='not found'):
        load_graph(write_graph(tmp_path, 'processes:\n  - {name: a, node: no-such-node}\n'))


def test_respawn_keys_follow_ros_launch_and_are_checked(tmp_path):
    spec, = load_graph(write_graph(tmp_path, """
        processes:
          - {name: a, command: [sleep], respawn: true, respawn_delay: 0.5,
             respawn_max_retries: 3}
        """))
    assert (spec.respawn, spec.respawn_delay_s, spec.respawn_max_retries) == (True, 0.5, 3)
    for bad, named in (('respawn: "yes"', 'respawn'), ('respawn_delay: -1', 'respawn_delay'),
                       ('respawn_max_retries: 1.5', 'respawn_max_retries')):
        with pytest.raises(GraphConfigError, match=named):
            load_graph(write_graph(tmp_path, f'processes:\n  - {{name: a, command: [sleep], '
                                             f'{bad}}}\n'))


def test_respawn_gives_up_after_its_retries_and_says_so(tmp_path):
    graph = write_graph(tmp_path, f"""
        processes:
          - name: flaky
            command: {py('import sys; print("up", flush=True); sys.exit(5)')}
            respawn: true
            respawn_delay: 0.2
            respawn_max_retries: 2
        """)
    result = subprocess.run([venv_script('safedrive-launch'), str(graph)],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 5, result.stdout + result.stderr
    assert result.stdout.count('[flaky] up') == 3
    assert result.stdout.count('flaky exited with code 5: respawning in 0.2 s') == 2
    assert 'no respawn left (2 used)' in result.stdout


def test_a_dying_process_stops_the_graph_with_its_exit_code(tmp_path):
    graph = write_graph(tmp_path, f"""
        processes:
          - name: steady
            command: {py(SLEEPER)}
            ready_line: ready
          - name: crasher
            command: {py('import sys, time; time.sleep(1); print("bye"); sys.exit(3)')}
        """)
    result = subprocess.run([venv_script('safedrive-launch'), str(graph)],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 3, result.stdout + result.stderr
    assert '[crasher] bye' in result.stdout
    assert 'crasher exited with code 3: stopping the others' in result.stdout
    assert 'steady=' in result.stdout and 'crasher=3' in result.stdout


def test_ctrl_c_stops_every_process(tmp_path):
    pid_dir = tmp_path / 'pids'
    pid_dir.mkdir()
    code = (f'import os, time; open(os.path.join({str(pid_dir)!r}, str(os.getpid())), "w"); '
            'print("ready", flush=True); time.sleep(60)')
    graph = write_graph(tmp_path, f"""
        processes:
          - {{name: one, command: {py(code)}, ready_line: ready}}
          - {{name: two, command: {py(code)}, ready_line: ready}}
        """)
    with ManagedProcess([venv_script('safedrive-launch'), graph]) as launch:
        launch.wait_for_line('all 2 processes started', timeout=30)
        os.killpg(launch.process.pid, signal.SIGINT)
        assert launch.process.wait(30) == 0
    pids = [int(p.name) for p in pid_dir.iterdir()]
    assert len(pids) == 2
    time.sleep(0.2)
    for pid in pids:
        with pytest.raises(ProcessLookupError):
            os.kill(pid, 0)


def test_first_exit_sees_a_dead_process_even_without_waiting(tmp_path):
    launcher = Launcher([ProcessSpec('quick', [sys.executable, '-c', 'raise SystemExit(4)'])],
                        output=open(os.devnull, 'w'))
    launcher.start()
    launcher.children['quick'].wait(30)
    assert launcher.first_exit(timeout_s=0.0) == ('quick', 4)
    launcher.stop()


def test_a_measuring_launcher_reports_a_crash_instead_of_respawning():
    spec = ProcessSpec('quick', [sys.executable, '-c', 'raise SystemExit(6)'], respawn=True)
    launcher = Launcher([spec], output=open(os.devnull, 'w'), respawn=False)
    launcher.start()
    launcher.children['quick'].wait(30)
    assert launcher.first_exit(timeout_s=1.0) == ('quick', 6)
    assert launcher.respawns == {}
    launcher.stop()


def test_nice_lowers_a_process_priority_and_is_checked(tmp_path):
    # The display node runs at a lower CPU priority than the safety chain (graph.yaml).
    shipped = {s.name: s.nice for s in load_graph(PACKAGE / 'config' / 'graph.yaml',
                                                  {'HAPTICS_PORT': '/tmp/x'})}
    assert shipped['viz'] > 0
    assert all(shipped[n] == 0 for n in ('detect', 'ranging', 'tracker', 'danger', 'haptics'))
    graph = write_graph(tmp_path, f"""
        processes:
          - name: low
            command: {py('import os; print("nice", os.nice(0), flush=True)')}
            nice: 7
        """)
    result = subprocess.run([venv_script('safedrive-launch'), str(graph)],
                            capture_output=True, text=True, timeout=60)
    assert f'nice {os.nice(0) + 7}' in result.stdout, result.stdout + result.stderr
    for bad in ('-1', '20', '2.5', 'true'):
        with pytest.raises(GraphConfigError, match=r'nice .*expected an integer from 0 to 19'):
            load_graph(write_graph(tmp_path, f'processes:\n  - {{name: a, command: [sleep], '
                                             f'nice: {bad}}}\n'))
