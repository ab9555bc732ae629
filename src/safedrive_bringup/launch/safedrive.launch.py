# SPDX-License-Identifier: Apache-2.0
"""ros2 launch safedrive_bringup safedrive.launch.py [haptics_port:=/dev/ttyUSB0]

For colcon users with a full ROS 2 install; the same graph as config/graph.yaml, which
safedrive-launch runs where `ros2 launch` is not available. Untested here (no launch).
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

NODES = [('safedrive_detect', 'safedrive-detect', 'detect'),
         ('safedrive_ranging', 'safedrive-ranging', 'ranging'),
         ('safedrive_tracker', 'safedrive-tracker', 'tracker'),
         ('safedrive_danger', 'safedrive-danger', 'danger'),
         ('safedrive_haptics', 'safedrive-haptics', 'haptics'),
         ('safedrive_viz', 'safedrive-viz', 'viz')]


def generate_launch_description():
    actions = [DeclareLaunchArgument('haptics_port', default_value='/dev/ttyUSB0')]
    for package, executable, name in NODES:
        params = [os.path.join(get_package_share_directory(package), 'config', 'params.yaml')]
        if name == 'haptics':
            params.append({'port': LaunchConfiguration('haptics_port')})
        # respawn as in config/graph.yaml: the haptic device shows the fault pattern
        # until the graph is whole again. ros2 launch stops nodes with SIGINT on Ctrl-C,
        # which the haptics node takes as the clean stop (device off).
        # The display runs at a lower CPU priority (graph.yaml's `nice: 10`).
        actions.append(Node(package=package, executable=executable, name=name,
                            parameters=params, output='screen',
                            respawn=True, respawn_delay=1.0,
                            prefix='nice -n 10' if name == 'viz' else None))
    return LaunchDescription(actions)
