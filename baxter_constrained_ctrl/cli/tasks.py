"""The sub-commands of the running controller's tasks: demo, send-path and teleop."""

from __future__ import annotations

import argparse
import sys
import time

from .bags import analysis_summary
from .common import draw_bar, text_output, write_json
from ..errors import InvalidInput
from ..interface import COMMAND_TYPES, CONTROLLER_NODE, PLANTS
from ..outputs import check_output_directory, check_output_file
from ..params import load_config, parse_overrides

MAX_TELEOP_SPEED_M_S = 0.5
"""teleop's largest speed [m/s] (the controller limits it further: servo_max_speed)."""


def cmd_demo(args: argparse.Namespace) -> int:
    """Mock + controller in separate processes over DDS, recorded, summarised."""
    from ..nodes.demo import run_demo
    args.bag = args.bag or time.strftime('out/demo-%Y%m%d-%H%M%S')
    check_output_directory(args.bag, '--bag', new=True)
    overrides = parse_overrides(args.set)
    if args.command_type is not None:
        overrides['command_type'] = args.command_type
    duration = {} if args.duration is None else {'duration': args.duration}
    load_config(args.config, {**overrides, **duration})
    goal = _path_goal(args.path, args) if args.path else None
    result = run_demo(args.config, args.duration, args.bag, overrides,
                      mock_overrides={'plant': args.plant} if args.plant else None, goal=goal)
    print(analysis_summary(result))
    ok = (result['max_abs_error_mm'] is not None and result['joint_limit_violations'] == 0
          and result['speed_limit_violations'] == 0)
    if goal is not None:
        print(_goal_summary(result['goal']))
        ok = ok and result['goal']['code'] == 'SUCCESSFUL'
    return 0 if ok else 1


def _path_goal(path: str, args: argparse.Namespace):
    """Return the goal of the waypoints file ``path`` with the tolerances ``args`` give."""
    from ..nodes.send_path import goal_from_waypoints
    from ..params.waypoints import read_waypoints
    table = read_waypoints(path)
    tolerances = {name: getattr(args, option, None) or 0.0 for name, option in (
        ('path_tolerance_m', 'path_tolerance'), ('goal_tolerance_m', 'goal_tolerance'),
        ('goal_time_tolerance_s', 'goal_time_tolerance'))}
    return goal_from_waypoints(table.times_s, table.offsets_m,
                               relative=getattr(args, 'relative', True), **tolerances)


def cmd_send_path(args: argparse.Namespace) -> int:
    """Send a waypoints file as a FollowToolPath goal; print its result."""
    from ..nodes.send_path import send_path
    check_output_file(args.json, '--json')
    goal = _path_goal(args.file, args)
    text = text_output(args)
    shown = []

    def feedback(progress: float, error_mm: float) -> None:
        shown.append(True)
        draw_bar('send-path', progress, f'{100 * progress:3.0f} %  |e| {error_mm:7.3f} mm')
    try:
        result = send_path(goal, args.node, feedback if sys.stderr.isatty() else None)
    finally:
        if shown:
            sys.stderr.write('\n')
    if not result['accepted']:
        print(f"goal rejected: {result['reason']}", file=text)
    else:
        print(_goal_summary(result), file=text)
    if args.json:
        write_json(result, args.json)
    if result.get('interrupted'):
        print('baxter_ctrl: interrupted; the goal was canceled', file=sys.stderr)
        return 130
    return 0 if result.get('code') == 'SUCCESSFUL' else 1


def _goal_summary(r: dict) -> str:
    if r.get('code') is None:
        return f"goal canceled: {r['error_string']}"
    why = f" ({r['error_string']})" if r['error_string'] else ''
    return (f"{r['code']}{why}: max |e| {r['max_error_mm']:.3f} mm, rms {r['rms_error_mm']:.3f} "
            f"mm, max |g| {r['max_constraint_error_mm']:.3f} mm, W_M = {r['W_M']:.4f}, "
            f"W_C = {r['W_C']:.2f}, fallbacks {r['fallbacks']}")


def cmd_teleop(args: argparse.Namespace) -> int:
    """Drive the controller's ~/tool_velocity from the keyboard."""
    from ..nodes.teleop import run_teleop
    if not 0 < args.step <= args.speed <= MAX_TELEOP_SPEED_M_S:
        raise InvalidInput(f'expected 0 < --step <= --speed <= {MAX_TELEOP_SPEED_M_S:g} m/s, '
                           f'got --step {args.step:g}, --speed {args.speed:g}')
    return run_teleop(args.node, args.speed, args.step, MAX_TELEOP_SPEED_M_S)


def add_parsers(sub) -> None:
    """Add demo, send-path and teleop to ``sub`` (argparse's sub-parsers)."""
    p = sub.add_parser('demo', help='mock Baxter + controller_node over DDS, recorded')
    p.add_argument('--config', help='parameter YAML for both nodes (default '
                   'config/controller.yaml)')
    p.add_argument('--duration', type=float, help='trajectory duration [s] (default: the '
                   "file's)")
    p.add_argument('--bag', metavar='DIR', help='bag directory (default out/demo-<time>)')
    p.add_argument('--command-type', choices=COMMAND_TYPES,
                   help="the command interface of both nodes (default: the file's); "
                   "baxter_joint_command is a real Baxter's JointCommand")
    p.add_argument('--plant', choices=PLANTS,
                   help="the mock's arm: kinematic integrator or MuJoCo with Baxter's "
                   "servo (default: the file's, else kinematic)")
    p.add_argument('--set', action='append', metavar='KEY=VALUE',
                   help='override one controller parameter (YAML value), repeatable')
    p.add_argument('--path', metavar='FILE', help='instead of the built-in trajectory, send '
                   'this waypoints file (offsets from the start) as a FollowToolPath goal')
    p.set_defaults(handler=cmd_demo)

    p = sub.add_parser('send-path', help='a waypoints file as a FollowToolPath goal to the '
                       'running controller; its result')
    p.add_argument('file', metavar='FILE', help='waypoints, CSV or YAML rows of t, x, y, z '
                   '[s, m] (doc/waypoints.md)')
    p.add_argument('--relative', action='store_true', help='positions are offsets from '
                   'where the path starts (default: in the base frame)')
    p.add_argument('--path-tolerance', type=float, metavar='M', help='largest |e| on the '
                   "way [m] (default: the node's path_tolerance; < 0: none)")
    p.add_argument('--goal-tolerance', type=float, metavar='M', help='largest |e| at the end '
                   "[m] (default: the node's goal_tolerance; < 0: none)")
    p.add_argument('--goal-time-tolerance', type=float, metavar='S', help='time after the '
                   "last point to come within it [s] (default: the node's)")
    p.add_argument('--node', default=CONTROLLER_NODE, help='controller node name (default '
                   f'{CONTROLLER_NODE})')
    p.add_argument('--json', metavar='FILE', help="write the result as JSON ('-': stdout)")
    p.set_defaults(handler=cmd_send_path)

    p = sub.add_parser('teleop', help="the controller's ~/tool_velocity from the keyboard")
    p.add_argument('--node', default=CONTROLLER_NODE, help='controller node name (default '
                   f'{CONTROLLER_NODE})')
    p.add_argument('--speed', type=float, default=0.01, metavar='M_S',
                   help='speed of a key [m/s] (default 0.01)')
    p.add_argument('--step', type=float, default=0.005, metavar='M_S',
                   help='change of the speed by + and - [m/s] (default 0.005)')
    p.set_defaults(handler=cmd_teleop)
