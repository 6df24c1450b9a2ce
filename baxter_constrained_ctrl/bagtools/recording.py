"""
Write an offline simulation as the same rosbag2 MCAP bag a live run records.

Each period becomes what the live system publishes: the joint state (positions, and the
velocities being executed), the command, the desired and the actual tool position, the
metrics, and a diagnostic; ``parameters.yaml`` beside it holds the run's settings.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import yaml

from .bagio import (BagWriter, float64_array, joint_state, point_stamped, topics_for,
                    TYPESTORE, write_bag_info)
from ..interface import (CONTROLLER_NODE, DESIRED_TOPIC, DIAGNOSTICS_TOPIC, METRICS_TOPIC,
                         private_name, TOOL_TOPIC)
from ..params import ControllerConfig
from ..report import RunReport
from ..runtime.metrics import period_metrics

EPOCH_NS = 1_700_000_000 * 1_000_000_000
"""Simulated time starts here (a plausible wall-clock time; 0 reads as 'unset' in tools)."""


def write_parameters(bag: str | Path, config: ControllerConfig) -> None:
    """Store every setting of the run as ``parameters.yaml``, and the bag's format version."""
    document = {CONTROLLER_NODE: {'ros__parameters': config.as_dict()}}
    (Path(bag) / 'parameters.yaml').write_text(yaml.safe_dump(document))
    write_bag_info(bag)


def write_simulation_bag(bag: str | Path, config: ControllerConfig, report: RunReport) -> None:
    """Record ``report.records`` (from ``simulate(..., keep_records=True)``) as a bag."""
    joints = list(config.joints)
    config = config.with_values(command_type='float64_array')     # what is written below
    states, commands = config.joint_state_topic, config.resolved_command_topic
    with BagWriter(bag, topics_for(config)) as writer:
        write_parameters(bag, config)
        fallbacks = 0
        for record in report.records:
            t_ns = EPOCH_NS + int(round(record.t * 1e9))
            fallbacks += record.status == 'fallback'
            writer.write_message(states, t_ns,
                                 joint_state(t_ns, joints, record.q, record.theta_dot))
            writer.write_message(commands, t_ns,
                                 float64_array(record.theta_dot))
            writer.write_message(private_name(DESIRED_TOPIC), t_ns,
                                 point_stamped(t_ns, record.p_d))
            writer.write_message(private_name(TOOL_TOPIC), t_ns,
                                 point_stamped(t_ns, record.p))
            metrics = period_metrics(record.w_M, record.w_C, record.constraint_velocity,
                                     record.p_d - record.p, record.step_time_s, 0.0, record.t,
                                     config.alpha, fallbacks, joints, record.theta_dot)
            writer.write_message(private_name(METRICS_TOPIC), t_ns,
                                 joint_state(t_ns, list(metrics), list(metrics.values())))
            if record is report.records[-1] or round(record.t / config.dt_s) % 100 == 0:
                writer.write_message(DIAGNOSTICS_TOPIC, t_ns, _diagnostic(t_ns, record.status))


def _diagnostic(t_ns: int, status: str):
    types = TYPESTORE.types
    level = 0 if status in ('solved',) else 1
    mode = 'tracking'
    values = [types['diagnostic_msgs/msg/KeyValue'](key='mode', value=mode),
              types['diagnostic_msgs/msg/KeyValue'](key='status', value=status)]
    entry = types['diagnostic_msgs/msg/DiagnosticStatus'](
        level=np.uint8(level), name='simulate: constrained controller', message=mode,
        hardware_id='simulation', values=values)
    header = types['std_msgs/msg/Header'](
        stamp=types['builtin_interfaces/msg/Time'](sec=t_ns // 10 ** 9, nanosec=t_ns % 10 ** 9),
        frame_id='')
    return types['diagnostic_msgs/msg/DiagnosticArray'](header=header, status=[entry])
