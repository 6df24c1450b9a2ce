"""Test configuration: keep DDS discovery on loopback before any rclpy import."""

import os

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
