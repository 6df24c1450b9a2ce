"""nodes/recorder.py: what the demo's recorder says of the run it hears."""

from baxter_constrained_ctrl.bagtools.bagio import BagWriter
from baxter_constrained_ctrl.nodes.recorder import BagRecorder
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
import pytest
import rclpy
from rclpy.context import Context


@pytest.fixture
def recorder(tmp_path):
    context = Context()
    rclpy.init(context=context, args=[])
    with BagWriter(tmp_path / 'bag') as writer:
        node = BagRecorder(writer, context=context)
        yield node
        node.destroy_node()
    rclpy.shutdown(context=context)


def diagnostic(mode: str, faults: str) -> DiagnosticArray:
    return DiagnosticArray(status=[DiagnosticStatus(values=[
        KeyValue(key='mode', value=mode), KeyValue(key='faults', value=faults)])])


def test_it_hears_everything_only_once_the_controller_has_fresh_joint_states(recorder):
    # the recorder may hear the mock's joint states before the controller does: a
    # ~/start then would be refused for want of a fresh joint state
    assert recorder.waiting_for() == ('nothing heard on /diagnostics, /right_arm_velocity_'
                                      'controller/commands, /robot/joint_states')
    recorder.heard.update({recorder.joint_state_topic, recorder.command_topic, '/diagnostics'})
    recorder._on_diagnostics(diagnostic('idle', 'stale_input'))
    assert not recorder.hears_everything()
    assert recorder.waiting_for() == "the controller's faults: stale_input"
    recorder._on_diagnostics(diagnostic('idle', ''))
    assert recorder.hears_everything()
    recorder._on_diagnostics(diagnostic('idle', 'robot_disabled'))
    assert not recorder.hears_everything()
