# SPDX-License-Identifier: Apache-2.0
"""node_main's executor: rclpy's EventsExecutor by default, the Python one on request;
both run a subscription callback and a steady-clock timer."""
import time

from builtin_interfaces.msg import Time
import pytest
import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.executors import SingleThreadedExecutor
from safedrive_common import node_main


@pytest.fixture
def context():
    rclpy.init()
    yield
    rclpy.try_shutdown()


@pytest.mark.parametrize('choice, single', [(None, False), ('events', False),
                                            ('single', True)])
def test_the_executor_choice_spins_callbacks_and_timers(context, monkeypatch, choice, single):
    if choice is None:
        monkeypatch.delenv('SAFEDRIVE_EXECUTOR', raising=False)
    else:
        monkeypatch.setenv('SAFEDRIVE_EXECUTOR', choice)
    executor = node_main._single_threaded_executor()
    assert isinstance(executor, SingleThreadedExecutor) == single, type(executor)
    node = rclpy.create_node('executor_choice_test')
    got, ticks = [], []
    node.create_subscription(Time, 'executor_choice', lambda m: got.append(m.sec), 10)
    publisher = node.create_publisher(Time, 'executor_choice', 10)
    node.create_timer(0.05, lambda: ticks.append(1),
                      clock=Clock(clock_type=ClockType.STEADY_TIME))
    executor.add_node(node)
    deadline = time.monotonic() + 10.0
    while (not got or len(ticks) < 3) and time.monotonic() < deadline:
        publisher.publish(Time(sec=7))
        executor.spin_once(timeout_sec=node_main.SPIN_SLICE_S)
    node.destroy_node()
    assert got and len(ticks) >= 3, (got, ticks)
