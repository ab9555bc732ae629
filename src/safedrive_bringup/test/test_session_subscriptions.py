# SPDX-License-Identifier: Apache-2.0
"""Before a bag plays, the session waits for every node's subscriptions, not one a topic."""
from safedrive_bringup.graph_config import load_graph
from safedrive_bringup.session import expected_subscriptions, NODE_SUBSCRIPTIONS
from safedrive_common.paths import package_share

CONFIG = package_share('safedrive_bringup') / 'config'


def test_the_default_graph_waits_for_viz_beside_each_safety_consumer():
    counts = expected_subscriptions(load_graph(CONFIG / 'graph.yaml', {'HAPTICS_PORT': 'x'}))
    assert counts == {'/camera/image_raw': 1, '/camera/camera_info': 2, '/detections': 2,
                      '/ranged_objects': 2, '/tracks': 2, '/danger': 2, '/vehicle/twist': 2}


def test_the_camera_only_graph_counts_egomotion_too():
    graph = load_graph(CONFIG / 'graph_camera_only.yaml', {'HAPTICS_PORT': 'x'})
    counts = expected_subscriptions(graph)
    assert counts['/camera/image_raw'] == 2 and counts['/detections'] == 3
    # tracker and danger read the camera's ego speed under its remapped name
    assert counts['/vehicle/twist_camera'] == 2 and '/vehicle/twist' not in counts


def test_every_graph_node_is_known():
    graph = load_graph(CONFIG / 'graph.yaml', {'HAPTICS_PORT': 'x'})
    names = {spec.argv[0].rsplit('/', 1)[-1] for spec in graph}
    assert names <= set(NODE_SUBSCRIPTIONS), names - set(NODE_SUBSCRIPTIONS)
