"""
One parameter schema for the offline tools and the ROS nodes, both nodes' schemas in it.

`controller` holds ``controller_node``'s parameters and the frozen `ControllerConfig`,
`mock` ``mock_baxter``'s, `schema` the `ParameterSpec` they are made of and the rules
every text and YAML file is read by, `files` the reading and writing of ROS 2 parameter
files, `waypoints` the files of parameter ``waypoints_file``.
"""

from .controller import CONTROLLER_PARAMETERS, ControllerConfig, EXECUTORS, PAPER_THETA0, SPECS
from .files import (load_config, node_specs, parse_overrides, read_node_parameters,
                    read_parameter_file, two_node_parameters)
from .mock import MOCK_PARAMETERS, MOCK_SPECS
from .schema import ParameterSpec, validate
from .waypoints import MAX_WAYPOINTS, read_waypoints, WaypointTable

__all__ = ['CONTROLLER_PARAMETERS', 'ControllerConfig', 'EXECUTORS', 'load_config',
           'MAX_WAYPOINTS', 'MOCK_PARAMETERS', 'MOCK_SPECS', 'node_specs', 'PAPER_THETA0',
           'ParameterSpec', 'parse_overrides', 'read_node_parameters', 'read_parameter_file',
           'read_waypoints', 'SPECS', 'two_node_parameters', 'validate', 'WaypointTable']
