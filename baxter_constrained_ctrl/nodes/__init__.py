"""The ROS 2 shells: controller_node, mock_baxter, the recorder, the demo and the bench."""

from .startup import guard_node_program

guard_node_program()       # ``python -m ...nodes.<node>``: Ctrl-C while importing, one line
