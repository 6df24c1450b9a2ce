"""
``baxter_ctrl export BAG``: a copy of a recorded run with the arm's transforms, for Foxglove.

Every message of BAG is copied unchanged (topic, type, bytes, receive time). Added are:

- ``/tf`` (tf2_msgs/msg/TFMessage): at every joint state of the run, one transform per
  moving URDF joint (parent link -> child link), from `ArmModel`'s forward kinematics at
  the recorded angles, stamped with the joint state's stamp, logged at its receive time;
  what ``robot_state_publisher`` would publish;
- ``/tf_static``, once at the start: the fixed joints, and the method's two points, the
  tool ``E`` (`TOOL_FRAME`, on ``tool_link``) and the constraint point ``C``
  (`CONSTRAINT_FRAME`, on ``constraint_link``) with their offsets;
- ``/robot_description`` (the package's URDF), if the run did not record it.

Foxglove's 3-D panel then draws the URDF moving, with the plane and the paths of
``/controller_node/markers`` where the run recorded them (doc/foxglove_layout.json).

A bag cut off or damaged is exported as far as it reads, as ``analyze`` reads it; an
export that fails leaves no directory behind.
"""

from __future__ import annotations

from pathlib import Path
import shutil

import numpy as np
import pinocchio as pin

from .analysis import run_config
from .bagio import (BAG_INFO, BagWriter, check_bag_directory, read_raw_bag,
                    read_until_damaged,
                    TYPESTORE)
from ..errors import BagError
from ..interface import ROBOT_DESCRIPTION_TOPIC, TOPIC_TYPES
from ..model.kinematics import ArmModel, KinematicState
from ..model.urdf_tree import urdf_joints, UrdfJoint
from ..resources import urdf_path

TOOL_FRAME = 'tool_E'
CONSTRAINT_FRAME = 'constraint_C'
TF_TYPE = 'tf2_msgs/msg/TFMessage'
_T = TYPESTORE.types


def _stamp(t_ns: int):
    return _T['builtin_interfaces/msg/Time'](sec=int(t_ns // 1_000_000_000),
                                             nanosec=int(t_ns % 1_000_000_000))


def transform_stamped(t_ns: int, parent: str, child: str, placement: pin.SE3):
    """Build a geometry_msgs/TransformStamped of the typestore: ``child`` in ``parent``."""
    x, y, z = placement.translation
    qx, qy, qz, qw = pin.Quaternion(placement.rotation).coeffs()
    return _T['geometry_msgs/msg/TransformStamped'](
        header=_T['std_msgs/msg/Header'](stamp=_stamp(t_ns), frame_id=parent),
        child_frame_id=child,
        transform=_T['geometry_msgs/msg/Transform'](
            translation=_T['geometry_msgs/msg/Vector3'](x=float(x), y=float(y), z=float(z)),
            rotation=_T['geometry_msgs/msg/Quaternion'](x=float(qx), y=float(qy), z=float(qz),
                                                        w=float(qw))))


def joint_transforms(state: KinematicState, joints: list[UrdfJoint], t_ns: int) -> list:
    """Return ``parent -> child`` of every joint in ``joints`` at ``state``'s configuration."""
    return [transform_stamped(t_ns, j.parent, j.child,
                              state.placement(j.parent).actInv(state.placement(j.child)))
            for j in joints]


def _point(t_ns: int, link: str, name: str, offset_m) -> object:
    return transform_stamped(t_ns, link, name, pin.SE3(np.eye(3), np.asarray(offset_m, float)))


def _arm_angles(msg, joints: tuple[str, ...]) -> np.ndarray | None:
    names = list(msg.name)
    if len(msg.position) != len(names) or not all(j in names for j in joints):
        return None
    q = np.asarray(msg.position, dtype=float)[[names.index(j) for j in joints]]
    return q if np.all(np.isfinite(q)) else None


def default_output(bag: str | Path) -> Path:
    """Return where `export_bag` writes by default: ``BAG_tf`` beside the bag."""
    bag = Path(bag)
    return bag.with_name(bag.name + '_tf')


def export_bag(bag: str | Path, out: str | Path | None = None,
               config_file: str | None = None) -> dict:
    """
    Write the copy of ``bag`` with /tf, /tf_static (and /robot_description); summarise.

    A damaged bag (cut off, corrupt) is exported as far as it reads, as ``analyze`` reads
    it: the summary says ``complete: False`` and why reading stopped (``read_error``). A
    bag that gives no copy with /tf is refused, and nothing is left at ``out``.
    """
    source = check_bag_directory(bag)
    out = Path(out) if out is not None else default_output(source)
    config = run_config(source, config_file)
    messages, error = read_until_damaged(read_raw_bag(source))
    topics = {m.topic: m.msgtype for m in messages}
    has_description = ROBOT_DESCRIPTION_TOPIC in topics
    added = {'/tf': TF_TYPE, '/tf_static': TF_TYPE,
             ROBOT_DESCRIPTION_TOPIC: TOPIC_TYPES[ROBOT_DESCRIPTION_TOPIC]}
    writer = BagWriter(out, {**added, **topics})     # refuses an ``out`` that exists
    try:
        with writer:
            counts = _write_copy(writer, messages, config, has_description)
        if counts['tf'] == 0:
            raise BagError(f'{source}: no joint states of the arm on '
                           f'{config.joint_state_topic}: nothing to export')
        for name in ('parameters.yaml', BAG_INFO):     # so that analyze reads the copy too
            if (source / name).is_file():
                shutil.copyfile(source / name, out / name)
    except BaseException:
        shutil.rmtree(out, ignore_errors=True)           # no half-written copy stays behind
        raise
    return {'bag': str(out), 'messages_copied': counts['copied'], 'tf_messages': counts['tf'],
            'joint_states_skipped': counts['joint_states_skipped'],
            'frames': [j.child for j in urdf_joints()] + [TOOL_FRAME, CONSTRAINT_FRAME],
            'robot_description': 'recorded' if has_description else 'added',
            'complete': error is None, 'read_error': error}


def _write_copy(writer: BagWriter, messages: list, config, has_description: bool) -> dict:
    """Copy ``messages`` (`RawMessage`) into ``writer`` with the arm's transforms added."""
    arm = ArmModel(joint_names=tuple(config.joints))
    joints = urdf_joints()
    moving = [j for j in joints if j.kind != 'fixed']
    fixed = [j for j in joints if j.kind == 'fixed']
    counts = {'copied': 0, 'tf': 0, 'joint_states_skipped': 0}
    for index, message in enumerate(messages):
        t_ns = message.timestamp_ns
        if index == 0:
            state = arm.compute(np.zeros(arm.n))
            static = joint_transforms(state, fixed, t_ns) + [
                _point(t_ns, config.tool_link, TOOL_FRAME, config.tool_offset),
                _point(t_ns, config.constraint_link, CONSTRAINT_FRAME, config.constraint_offset)]
            writer.write_message('/tf_static', t_ns, _T[TF_TYPE](transforms=static))
            if not has_description:
                writer.write_message(ROBOT_DESCRIPTION_TOPIC, t_ns,
                                     _T[TOPIC_TYPES[ROBOT_DESCRIPTION_TOPIC]](
                                         data=urdf_path().read_text()))
        writer.write(message.topic, t_ns, message.data)
        counts['copied'] += 1
        if message.topic != config.joint_state_topic:
            continue
        try:
            msg = TYPESTORE.deserialize_cdr(message.data, message.msgtype)
        except Exception:  # noqa: B902 - a damaged message: copied as it is, no /tf for it
            msg = None
        q = None if msg is None else _arm_angles(msg, arm.joint_names)
        if q is None:
            counts['joint_states_skipped'] += 1
            continue
        stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        writer.write_message('/tf', t_ns, _T[TF_TYPE](
            transforms=joint_transforms(arm.compute(q), moving, stamp)))
        counts['tf'] += 1
    return counts
