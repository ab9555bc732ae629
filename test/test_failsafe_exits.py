# SPDX-License-Identifier: Apache-2.0
"""Every way a node can stop (safedrive_common.node_main), on a real rclpy process: only
SIGINT is a clean stop; SIGTERM, SIGHUP and an exception are not, and each still runs the
node's close() while it can publish (the haptics node withdraws the brake request there)."""
import signal
import sys
import textwrap

import pytest
from safedrive_common.testing import ManagedProcess

NODE = textwrap.dedent("""
    import sys
    from rclpy.node import Node
    from safedrive_common.node_main import run_node
    from std_msgs.msg import String

    class Probe(Node):
        def __init__(self):
            super().__init__('exit_probe')
            self.out = self.create_publisher(String, 'probe', 10)
            self.ticks = 0
            self.create_timer(0.05, self.tick)
            print('ready', flush=True)

        def tick(self):
            self.ticks += 1
            if sys.argv[1] == 'raise' and self.ticks == 5:
                raise RuntimeError('a bug in a callback')

        def close(self, clean=False):
            self.out.publish(String(data='last words'))    # the context is still up
            print(f'close clean={clean}', flush=True)

    sys.exit(run_node(Probe))
""")


@pytest.mark.parametrize('how, code, clean', [
    (signal.SIGINT, 0, True),
    (signal.SIGTERM, 128 + signal.SIGTERM, False),
    (signal.SIGHUP, 128 + signal.SIGHUP, False),
    ('raise', 1, False),
])
def test_only_sigint_is_a_clean_stop(how, code, clean):
    with ManagedProcess([sys.executable, '-c', NODE, 'raise' if how == 'raise' else 'run'],
                        name='probe') as node:
        node.wait_for_line('ready', timeout=30)
        if how != 'raise':
            node.process.send_signal(how)
        assert node.process.wait(20) == code, node.output()
        node.wait_for_line('close clean=', timeout=5)
    assert f'close clean={clean}' in node.output()
    assert 'Traceback' not in node.output() or how == 'raise'
