# SPDX-License-Identifier: Apache-2.0
"""The camera-only graph: egomotion is the only ego-speed source of tracker and danger."""
from pathlib import Path

from safedrive_bringup.graph_config import load_graph

GRAPH = Path(__file__).resolve().parents[2] / 'safedrive_bringup' / 'config' / \
    'graph_camera_only.yaml'
STANDARD = GRAPH.with_name('graph.yaml')


def remaps(spec):
    argv = spec.argv
    return dict(argv[i + 1].split(':=') for i, arg in enumerate(argv[:-1])
                if arg == '-r' and not argv[i + 1].startswith('__'))


def test_tracker_and_danger_read_the_camera_twist_and_never_the_bag_one():
    specs = {s.name: s for s in load_graph(GRAPH, {'HAPTICS_PORT': '/tmp/pty'})}
    standard = {s.name: s for s in load_graph(STANDARD, {'HAPTICS_PORT': '/tmp/pty'})}
    # The safety chain of graph.yaml, each node with the same parameters file.
    for name in ('detect', 'ranging', 'tracker', 'danger', 'haptics'):
        assert specs[name].argv[:6] == standard[name].argv[:6], name
    assert 'safedrive-egomotion' in specs['egomotion'].argv[0]
    camera_twist = remaps(specs['egomotion'])['vehicle/twist']
    assert camera_twist != '/vehicle/twist'
    for name in ('tracker', 'danger'):
        assert remaps(specs[name]) == {'vehicle/twist': camera_twist}, name
