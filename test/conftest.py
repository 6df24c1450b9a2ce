"""
Test configuration: DDS on loopback and on a domain of this run's own, before any rclpy import.

``ROS_DOMAIN_ID`` is drawn at random (unless the caller set one) so that two test runs on
one machine never hear each other's nodes; child processes inherit both variables.
"""

import os
from random import SystemRandom

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.setdefault('ROS_DOMAIN_ID', str(SystemRandom().randint(1, 100)))

from pathlib import Path  # noqa: E402, I100 - after the environment is set

from helpers import CAMPAIGN, record_row  # noqa: E402
import pytest  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture
def campaign():
    """Record one row of the reliability table: what was tried and what was seen."""
    return record_row


def pytest_sessionfinish(session, exitstatus):
    """Write the reliability table of this run to out/reliability.md (doc/reliability.md)."""
    if not CAMPAIGN:
        return
    lines = ['| input or fault | tries | behaviour required | behaviour seen |',
             '|---|---|---|---|']
    lines += [f"| {r['scenario']} | {r['tries']} | {r['required']} | {r['seen']} |"
              for r in CAMPAIGN]
    table = '\n'.join(lines) + '\n'
    out = ROOT / 'out'
    out.mkdir(exist_ok=True)
    (out / 'reliability.md').write_text(table)


@pytest.fixture(scope='session')
def simulated_bag(tmp_path_factory):
    """Write a closed-form run of 0.5 s with the package's writer (50 periods)."""
    from baxter_constrained_ctrl.bagtools.recording import write_simulation_bag
    from baxter_constrained_ctrl.offline.simulation import simulate
    from helpers import default_config
    config = default_config(duration=0.5, controller='closed_form')
    bag = tmp_path_factory.mktemp('simulated') / 'sim'
    write_simulation_bag(bag, config, simulate(config, keep_records=True))
    return bag


@pytest.fixture(scope='session')
def simulated_qp_run(tmp_path_factory):
    """Simulate 2 s of the QP (raw scaling) and write its bag; return (report, bag)."""
    from baxter_constrained_ctrl.bagtools.recording import write_simulation_bag
    from baxter_constrained_ctrl.offline.simulation import simulate
    from helpers import default_config
    config = default_config(duration=2.0, scaling='raw')
    report = simulate(config, 'qp', keep_records=True)
    bag = tmp_path_factory.mktemp('simulated_qp') / 'sim'
    write_simulation_bag(bag, config, report)
    return report, bag


@pytest.fixture
def ros():
    """Yield (make_controller, probe, context, executor) on a fresh rclpy context."""
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter
    from baxter_constrained_ctrl.nodes.controller_node import ControllerNode
    from ros_probe import Probe
    context = Context()
    rclpy.init(context=context, args=[])
    executor = SingleThreadedExecutor(context=context)
    nodes = []

    def make_controller(**overrides):
        params = [Parameter(k, value=v) for k, v in overrides.items()]
        node = ControllerNode(context=context, parameter_overrides=params)
        executor.add_node(node)
        nodes.append(node)
        return node
    probe = Probe(context, executor)
    yield make_controller, probe, context, executor
    for node in nodes:
        node.destroy_node()
    probe.node.destroy_node()
    executor.shutdown()
    rclpy.shutdown(context=context)
