# SPDX-License-Identifier: Apache-2.0
"""DDS never sends a packet off this machine: every socket of every graph process is on
127.0.0.1 (the Fast DDS profile, safedrive_common/fastdds.xml)."""
import ipaddress
import os
from pathlib import Path
import re
import time

from safedrive_bringup.graph_config import load_graph
from safedrive_common.testing import ManagedProcess, process_sockets, RosPeer, venv_script

GRAPH = Path(__file__).resolve().parents[1] / 'src' / 'safedrive_bringup' / 'config' / 'graph.yaml'
# Topics with a publisher and a subscriber inside the graph: proof that discovery worked.
GRAPH_TOPICS = ('/detections', '/danger')


def non_loopback(sockets):
    bad = []
    for protocol, local, remote in sockets:
        local_ip, remote_ip = ipaddress.ip_address(local[0]), ipaddress.ip_address(remote[0])
        # A remote address of 0.0.0.0 / :: is an unconnected socket; any other must be lo.
        if not local_ip.is_loopback or not (remote_ip.is_unspecified or remote_ip.is_loopback):
            bad.append((protocol, local, remote))
    return bad


def test_every_socket_of_the_graph_is_on_loopback(tmp_path):
    launch = ManagedProcess([venv_script('safedrive-launch'), GRAPH,
                             '--var', f'HAPTICS_PORT={tmp_path / "no_device"}'])
    with launch:
        launch.wait_for_line('processes started', timeout=120)
        started = len(load_graph(GRAPH, {'HAPTICS_PORT': 'x'}))
        assert sum('[launch] started' in line for line in launch.lines) == started >= 5
        peer = RosPeer('network_probe')
        try:
            # Discovery went over these sockets: every graph topic has both ends matched.
            peer.wait_until(lambda: all(peer.node.count_publishers(t) and
                                        peer.node.count_subscribers(t) for t in GRAPH_TOPICS),
                            'the graph nodes to discover each other', timeout_s=60)
            time.sleep(1.0)     # user-traffic sockets open once endpoints have matched
            # The newest pid of each process (a node may have been respawned meanwhile).
            pids = {m.group(1): int(m.group(2)) for m in
                    (re.search(r'(?:started|respawned) (\w+) \(pid (\d+)\)', line)
                     for line in launch.lines) if m}
            pids = {name: pid for name, pid in pids.items() if os.path.exists(f'/proc/{pid}')}
            assert len(pids) >= 4, launch.output()[-3000:]
            pids['test'] = os.getpid()
            sockets = {name: process_sockets(pid) for name, pid in pids.items()}
        finally:
            peer.close()
    for name, found in sockets.items():
        assert len([s for s in found if s[0] == 'udp']) >= 2, f'{name}: {found}'
        assert non_loopback(found) == [], f'{name} binds beyond loopback: {found}'


def test_the_check_sees_a_socket_bound_to_every_interface():
    import socket
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(('0.0.0.0', 0))
        port = probe.getsockname()[1]
        found = process_sockets(os.getpid())
    assert ('udp', ('0.0.0.0', port), ('0.0.0.0', 0)) in non_loopback(found)
