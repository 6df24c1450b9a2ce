"""
``baxter_ctrl export``: the copy's /tf, read back with mcap's own ROS 2 decoder (not rosbags).

The tool position composed from /tf and /tf_static must be the one the package's kinematics
computes from the same joint state, to 0.01 mm; and the Foxglove layout's plots must name
the metrics at the indices the node publishes them. A damaged bag is exported as far as
it reads; an export that fails leaves nothing behind.
"""

from collections import Counter
import json
from pathlib import Path

from baxter_constrained_ctrl.bagtools.analysis import analyze_bag, run_config
from baxter_constrained_ctrl.bagtools.export import CONSTRAINT_FRAME, export_bag, TOOL_FRAME
from baxter_constrained_ctrl.cli import main
from baxter_constrained_ctrl.factory import build_constrained_arm
from baxter_constrained_ctrl.runtime.metrics import period_metrics
from helpers import damaged_sample
from mcap_ros2.reader import read_ros2_messages
import numpy as np
import pinocchio as pin
import pytest
from rosbags.rosbag2 import Reader

ROOT = Path(__file__).resolve().parent.parent
BAG = ROOT / 'bags' / 'demo_qp'


def _se3(transform) -> pin.SE3:
    t, r = transform.translation, transform.rotation
    return pin.SE3(pin.Quaternion(r.w, r.x, r.y, r.z).toRotationMatrix(),
                   np.array([t.x, t.y, t.z]))


def _in_base(frame: str, tree: dict) -> pin.SE3:
    """Compose parent transforms from ``frame`` up to the root (right_arm_mount)."""
    pose = pin.SE3.Identity()
    while frame in tree:
        parent, placement = tree[frame]
        pose = placement * pose
        frame = parent
    assert frame == 'right_arm_mount'
    return pose


def _stamp(header) -> int:
    return header.stamp.sec * 1_000_000_000 + header.stamp.nanosec


def test_export_tf_gives_the_tool_position_of_the_kinematics(tmp_path):
    out = tmp_path / 'demo_qp_tf'
    result = export_bag(BAG, out)
    assert result['robot_description'] == 'recorded'    # the demo records it
    static, tf, states, topics = {}, [], {}, Counter()
    for message in read_ros2_messages(str(next(out.glob('*.mcap')))):
        topic, msg = message.channel.topic, message.ros_msg
        topics[topic] += 1
        if topic == '/tf_static':
            static.update({t.child_frame_id: (t.header.frame_id, _se3(t.transform))
                           for t in msg.transforms})
        elif topic == '/tf':
            tf.append(msg)
        elif topic == '/robot/joint_states':
            states[_stamp(msg.header)] = dict(zip(msg.name, msg.position))
    with Reader(BAG) as reader:
        source = Counter({c.topic: c.msgcount for c in reader.connections})
    assert topics == source + Counter({'/tf': len(states), '/tf_static': 1})
    assert {TOOL_FRAME, CONSTRAINT_FRAME} <= set(static)
    config = run_config(BAG)
    system = build_constrained_arm(config)
    worst = {TOOL_FRAME: 0.0, CONSTRAINT_FRAME: 0.0}
    for msg in tf[::5]:
        stamp = _stamp(msg.transforms[0].header)
        tree = dict(static)
        tree.update({t.child_frame_id: (t.header.frame_id, _se3(t.transform))
                     for t in msg.transforms})
        evaluation = system.evaluate([states[stamp][j] for j in config.joints], False)
        for frame, expected in ((TOOL_FRAME, evaluation.tool_position_m),
                                (CONSTRAINT_FRAME, evaluation.constraint_position_m)):
            error = np.abs(_in_base(frame, tree).translation - expected).max()
            worst[frame] = max(worst[frame], error)
    assert max(worst.values()) < 1e-5, worst          # 0.01 mm
    assert (out / 'parameters.yaml').read_text() == (BAG / 'parameters.yaml').read_text()


def test_export_cli_refuses_an_existing_output(tmp_path, capsys):
    assert main(['export', str(BAG), '--out', str(tmp_path)]) == 2
    assert 'exists already; give a new directory' in capsys.readouterr().err


def test_foxglove_layout_plots_the_metrics_it_names():
    layout = json.loads((ROOT / 'doc' / 'foxglove_layout.json').read_text())
    names = list(period_metrics(0.0, 0.0, 0.0, np.zeros(3), 0.0, 0.0, 0.0, 0.0, 0, (),
                                np.zeros(0)))
    plotted = {}
    for panel_id, config in layout['configById'].items():
        for path in config.get('paths', []):
            topic, _, field = path['value'].partition('.')
            assert topic == '/controller_node/metrics', path
            index = int(field.removeprefix('position[').removesuffix(']'))
            plotted[path['label']] = index
    assert set(plotted) == {'error_norm_mm', 'constraint_error_mm', 'w_M', 'w_C'}
    assert plotted == {label: names.index(label) for label in plotted}
    kinds = {panel_id.split('!')[0] for panel_id in layout['configById']}
    assert {'3D', 'Plot', 'DiagnosticSummary'} <= kinds
    three_d = next(c for p, c in layout['configById'].items() if p.startswith('3D!'))
    assert three_d['followTf'] == 'right_arm_mount'
    assert any(layer.get('topic') == '/robot_description'
               for layer in three_d['layers'].values())


@pytest.mark.parametrize('how, metadata', [('truncate', True), ('corrupt', True),
                                           ('truncate', False)],
                         ids=['cut off', 'corrupt', 'cut off, no metadata.yaml'])
def test_a_damaged_bag_is_exported_as_far_as_analyze_reads_it(tmp_path, capsys, how, metadata):
    bag = damaged_sample(tmp_path, how, metadata=metadata)
    analysed = analyze_bag(bag)
    out = tmp_path / 'copy'
    assert main(['export', str(bag), '--out', str(out)]) == 1
    said = capsys.readouterr()
    assert 'WARNING: bag incomplete, exported what could be read: ' in said.out
    assert 'Traceback' not in said.err
    copy = analyze_bag(out)                        # the copy is closed and whole
    assert copy['complete'] is True and copy['samples'] == analysed['samples']


def test_an_export_that_fails_leaves_nothing_behind(tmp_path, capsys):
    # settings naming a joint-state topic the bag does not have: no /tf can be made
    config = tmp_path / 'other.yaml'
    config.write_text('controller_node:\n  ros__parameters:\n'
                      '    joint_state_topic: /other/joint_states\n')
    out = tmp_path / 'copy'
    assert main(['export', str(BAG), '--out', str(out), '--config', str(config)]) == 2
    assert 'no joint states of the arm on /other/joint_states: nothing to export' in \
        capsys.readouterr().err
    assert not out.exists()
