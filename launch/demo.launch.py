"""
The mock demo: mock_baxter and controller_node with config/controller.yaml, and RViz's /tf.

    ros2 launch baxter_constrained_ctrl demo.launch.py [controller:=closed_form] [alpha:=0.7]

robot_state_publisher turns the mock's /robot/joint_states into /tf with the package's
URDF, so that RViz 2 (fixed frame ``right_arm_mount``) shows the arm beside
``/controller_node/markers``.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

PACKAGE = 'baxter_constrained_ctrl'


def generate_launch_description():
    """Return the mock, the controller and robot_state_publisher."""
    share = get_package_share_directory(PACKAGE)
    params = os.path.join(share, 'config', 'controller.yaml')
    with open(os.path.join(share, 'urdf', 'baxter_right_arm.urdf')) as urdf:
        robot_description = urdf.read()
    return LaunchDescription([
        DeclareLaunchArgument('controller', default_value='qp',
                              description='closed_form | qp'),
        DeclareLaunchArgument('alpha', default_value='0.5',
                              description='QP weight: 1 maximises w_M only, 0 w_C only'),
        Node(package=PACKAGE, executable='mock_baxter', name='mock_baxter',
             parameters=[params], output='screen'),
        Node(package=PACKAGE, executable='controller_node', name='controller_node',
             parameters=[params, {'controller': LaunchConfiguration('controller'),
                                  'alpha': LaunchConfiguration('alpha')}],
             output='screen'),
        Node(package='robot_state_publisher', executable='robot_state_publisher',
             name='robot_state_publisher',
             parameters=[{'robot_description': robot_description}],
             remappings=[('joint_states', '/robot/joint_states')]),
    ])
