"""
The controller for the real robot: controller_node with config/baxter.yaml.

    ros2 launch baxter_constrained_ctrl baxter.launch.py

It speaks Baxter's own interface (``command_type: baxter_joint_command``) and idles,
sending zero velocities, until ``ros2 service call /controller_node/start
std_srvs/srv/Trigger``. The bridge to the robot's ROS 1 and the safety rules come first:
doc/baxter_bringup.md.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch_ros.actions import Node

PACKAGE = 'baxter_constrained_ctrl'


def generate_launch_description():
    """Return the controller node with the robot's parameter file."""
    params = os.path.join(get_package_share_directory(PACKAGE), 'config', 'baxter.yaml')
    return LaunchDescription([
        Node(package=PACKAGE, executable='controller_node', name='controller_node',
             parameters=[params], output='screen'),
    ])
