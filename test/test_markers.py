"""
~/markers and /robot_description: the CDR writer against rclpy, then over DDS and into a bag.

The node tests use conftest.py's ``ros`` fixture (own context, single-threaded executor,
bounded spins); the probe plays a Baxter standing still at the paper's pose.
"""

from baxter_constrained_ctrl.bagtools.bagio import BagWriter, read_bag
from baxter_constrained_ctrl.factory import build_constrained_arm
from baxter_constrained_ctrl.model.chain_constraint import ConstraintAnchor
from baxter_constrained_ctrl.nodes.markers import (marker_array, marker_specs,
                                                   serialize_marker_array)
from baxter_constrained_ctrl.nodes.recorder import BagRecorder
from baxter_constrained_ctrl.resources import urdf_path
from baxter_constrained_ctrl.runtime.scene import SceneRecorder
from builtin_interfaces.msg import Time
from helpers import default_config, THETA0
import numpy as np
import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile
from rclpy.serialization import deserialize_message, serialize_message
from std_msgs.msg import String
from visualization_msgs.msg import Marker, MarkerArray

NAMESPACES = {'constraint', 'constraint_point', 'tool', 'desired_path', 'followed_path'}


def _scene(rows, points, rng):
    recorder = SceneRecorder(capacity=2000, min_interval_s=0.0)
    anchor = ConstraintAnchor(np.array([0.3, 0.1, 0.2]), np.eye(3), np.array(rows, float))
    for i in range(max(points, 1)):
        recorder.record(float(i), 0.0, anchor, rng.random(3), rng.random(3), rng.random(3),
                        0.2 * rng.random())
    return recorder.scene()


@pytest.mark.parametrize('rows', [[[0, 1, 0]], [[0, 1, 0], [1, 0, 0]], np.eye(3)])
@pytest.mark.parametrize('points', [1, 2, 7, 2500])
def test_cdr_writer_gives_the_message_rclpy_builds(rows, points):
    specs = marker_specs(_scene(rows, points, np.random.default_rng(points)))
    fast = serialize_marker_array(specs, 12, 345_678)
    reference = serialize_message(marker_array(specs, Time(sec=12, nanosec=345_678)))
    assert len(fast) == len(reference)
    assert deserialize_message(fast, MarkerArray) == deserialize_message(reference, MarkerArray)


def _latched():
    return QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)


def test_markers_and_robot_description_over_dds(ros):
    make, probe, context, executor = ros
    node = make()
    node.scene = SceneRecorder(capacity=30)        # small, to reach the bound in 2 s
    descriptions, arrays = [], []
    # subscribed after the node published it: only transient local delivers it
    probe.node.create_subscription(String, '/robot_description', descriptions.append,
                                   _latched())
    probe.node.create_subscription(MarkerArray, '/controller_node/markers', arrays.append, 10)

    def longest(name):
        return max((len(m.points) for a in arrays for m in a.markers if m.ns == name),
                   default=0)
    # 2 Hz: three arrays, and both paths at their bound of 30 points, then one array more

    def hold():                                    # the arm held at THETA0
        probe.publish(THETA0)
    probe.spin_until(lambda: descriptions and len(arrays) >= 3 and longest('desired_path')
                     == longest('followed_path') == 30, 10.0, 'three marker arrays with '
                     'both paths at 30 points', hold)
    count = len(arrays)
    probe.spin_until(lambda: len(arrays) > count, 10.0, 'the next marker array', hold)
    assert node.loop.mode == 'tracking'
    assert [d.data for d in descriptions] == [urdf_path().read_text()]
    assert len(arrays) >= 3                        # 2 Hz
    markers = {m.ns: m for m in arrays[-1].markers}
    assert set(markers) == NAMESPACES
    assert {m.header.frame_id for a in arrays for m in a.markers} == {'right_arm_mount'}
    # the plane through C at the start pose (the probe holds the arm at THETA0)
    start = build_constrained_arm(default_config()).evaluate(THETA0, False)
    plane = markers['constraint']
    assert plane.type == Marker.TRIANGLE_LIST and len(plane.points) == 6
    corners = np.unique(np.array([[p.x, p.y, p.z] for p in plane.points]), axis=0)
    np.testing.assert_allclose(corners.mean(axis=0), start.constraint_position_m, atol=1e-9)
    np.testing.assert_allclose(start.constraint_normals_base @ (
        corners - start.constraint_position_m).T, 0.0, atol=1e-9)
    point = markers['constraint_point'].pose.position
    np.testing.assert_allclose([point.x, point.y, point.z], start.constraint_position_m,
                               atol=1e-9)
    tool = markers['tool'].pose.position
    np.testing.assert_allclose([tool.x, tool.y, tool.z], start.tool_position_m, atol=1e-9)
    for name in ('desired_path', 'followed_path'):
        lengths = [len(m.points) for a in arrays for m in a.markers if m.ns == name]
        assert max(lengths) == 30, (name, lengths)       # bounded, and reached
    followed = markers['followed_path']
    assert len(followed.colors) == len(followed.points)
    assert all(c.g > 0.5 and c.r < 0.5 for c in followed.colors)    # standing still: in tol


def test_the_recorder_writes_the_description_and_the_markers(ros, tmp_path):
    make, probe, context, executor = ros
    writer = BagWriter(tmp_path / 'bag')
    written = []                                   # the topics, as the recorder writes them
    write = writer.write
    writer.write = lambda topic, *args: (written.append(topic), write(topic, *args))
    recorder = BagRecorder(writer, context=context)
    executor.add_node(recorder)
    make()
    try:
        probe.spin_until(lambda: {'/robot_description', '/controller_node/markers'} <= set(
            written), 10.0, 'the description and a marker array written', probe.publish)
    finally:
        executor.remove_node(recorder)
        recorder.destroy_node()
        writer.close()
    messages = list(read_bag(tmp_path / 'bag', ['/robot_description',
                                                '/controller_node/markers']))
    descriptions = [m.msg.data for m in messages if m.topic == '/robot_description']
    assert descriptions == [urdf_path().read_text()]
    arrays = [m.msg for m in messages if m.topic == '/controller_node/markers']
    assert arrays and {m.ns for m in arrays[-1].markers} == NAMESPACES
