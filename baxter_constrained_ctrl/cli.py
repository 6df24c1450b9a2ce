"""
``baxter_ctrl``: the package's command line (also ``python -m baxter_constrained_ctrl``).

Sub-commands: inspect, simulate, sweep, robustness, study, study-report, bench (and demo,
analyze, replay where installed), export (a bag with /tf for Foxglove), view (a run in
the browser), and the controller's task interface: send-path (a FollowToolPath goal) and
teleop (``~/tool_velocity`` from the keyboard).
Every error of the package is printed as one line ``baxter_ctrl: error: ...`` with exit
status 2; nothing is printed as a traceback.
"""

from __future__ import annotations

import argparse
import json
import math
import os
from pathlib import Path
import re
import signal
import sys
import time
from typing import Callable, Iterable

import numpy as np

from .errors import BaxterCtrlError, InvalidInput, shown
from .interface import (COMMAND_TYPES, CONTROLLER_NODE, PLANTS, SIMULATION_PLANTS,
                        SYNCHRONOUS)
from .outputs import check_output_directory, check_output_file
from .params import (ControllerConfig, load_config, MOCK_SPECS, ParameterSpec,
                     parse_overrides, SPECS)

Handler = Callable[[argparse.Namespace], int]
TIMING_OPTIONS = {'--publish-rate': 'publish_rate_hz', '--latency': 'latency_s',
                  '--jitter': 'jitter_s', '--command-latency': 'command_latency_s',
                  '--command-jitter': 'command_jitter_s', '--seed': 'seed'}
"""The plant timing options and the `PlantTiming` fields they set."""
BENCH_RATE_HZ, BENCH_DURATION_S = 500.0, 20.0
"""bench --node's defaults: control rate [Hz] and measured time [s]."""
MAX_BENCH_DURATION_S = 3600.0
MAX_TELEOP_SPEED_M_S = 0.5
"""teleop's largest speed [m/s] (the controller limits it further: servo_max_speed)."""


def _config(args: argparse.Namespace) -> ControllerConfig:
    overrides = parse_overrides(getattr(args, 'set', None))
    if getattr(args, 'controller', None):
        overrides['controller'] = args.controller
    return load_config(args.config, overrides)


def _write_json(data: dict, path: str | None) -> None:
    text = json.dumps(data, indent=2)
    if path in (None, '-'):
        print(text)
    else:
        Path(path).write_text(text + '\n')


def _parse_q(text: str) -> np.ndarray:
    try:
        values = [float(x) for x in text.split(',')]
    except ValueError:
        raise InvalidInput(f'--q expects 7 comma-separated angles [rad], got '
                           f'{shown(text)}') from None
    return np.array(values)


def _check_joint_limits(config: ControllerConfig, q: np.ndarray) -> None:
    from .model.kinematics import ArmModel
    ArmModel(joint_names=tuple(config.joints)).check_within_limits(q, '--q')


def cmd_inspect(args: argparse.Namespace) -> int:
    """Print the section 3 figures at one pose."""
    from .offline.inspect_pose import format_report, inspect_pose
    config, q = _config(args), _parse_q(args.q)
    _check_joint_limits(config, q)
    report = inspect_pose(config, q)
    print(json.dumps(report, indent=2) if args.json else format_report(report))
    return 0


def cmd_simulate(args: argparse.Namespace) -> int:
    """Run the paper's kinematic simulation and print its report."""
    from .offline.simulation import control_steps, simulate
    check_output_file(args.json, '--json')
    if args.bag:
        check_output_directory(args.bag, '--bag', new=True)
    if args.plant == SYNCHRONOUS:
        _refuse_given(args, TIMING_OPTIONS, 'to --plant kinematic or dynamic only (the '
                      'synchronous plant moves in step with the controller)')
    config = _config(args)
    control_steps(config)
    progress = _progress_bar('simulate') if sys.stderr.isatty() else None
    if args.plant == SYNCHRONOUS:
        report = simulate(config, keep_records=bool(args.bag), progress=progress)
    else:
        from .offline.closed_loop import simulate_plant
        report = simulate_plant(config, plant=args.plant, timing=_timing(args),
                                keep_records=bool(args.bag), progress=progress)
    if args.bag:
        from .bagtools.recording import write_simulation_bag
        write_simulation_bag(args.bag, config, report)
    summary = report.summary()
    if args.json:
        _write_json(summary, args.json)
    text = _text_output(args)
    print(_plain_summary(summary), file=text)
    if summary['tracking_lost']:
        print(f"tracking lost: {summary['tracking_lost']}", file=text)
    return 1 if summary['tracking_lost'] else 0


def _dest(option: str) -> str:
    """Return the attribute argparse keeps ``option`` (``--publish-rate``) in."""
    return option.lstrip('-').replace('-', '_')


def _text_output(args: argparse.Namespace):
    """Where the lines for a reader go: stdout, or stderr while stdout carries JSON."""
    return sys.stderr if getattr(args, 'json', None) == '-' else sys.stdout


def _timing(args: argparse.Namespace):
    from .offline.closed_loop import PlantTiming
    given = {name: getattr(args, _dest(option)) for option, name in TIMING_OPTIONS.items()}
    return PlantTiming(**{k: v for k, v in given.items() if v is not None})


def cmd_robustness(args: argparse.Namespace) -> int:
    """Run the controllers x configurations x plants matrix and print one table."""
    from .offline.robustness import cases, format_table, print_progress, run_matrix
    check_output_file(args.json, '--json')
    if args.axis == 'latency':
        return _robustness_latency(args)
    matrix = cases((args.controllers or 'closed_form,qp').split(','),
                   (args.configs or 'controller.yaml,paper.yaml').split(','),
                   (args.plants or ','.join(SIMULATION_PLANTS)).split(','))
    if args.out:
        check_output_directory(args.out, '--out', new=True)
    rows = run_matrix(matrix, args.jobs, _timing(args), print_progress, out=args.out)
    if args.json:
        _write_json({'rows': rows}, args.json)
    print(format_table(rows), file=_text_output(args))
    return 0


def _robustness_latency(args: argparse.Namespace) -> int:
    """Run the latency axis: its rows set their own timing and plants, keep no study."""
    from .offline.robustness import (format_latency_table, latency_cases, print_progress,
                                     run_latency_axis)
    _refuse_given(args, [o for o in TIMING_OPTIONS if o != '--seed'] + ['--plants', '--out'],
                  "to the plants axis only (the latency axis sets its rows' timing and "
                  'plants, and keeps no study directory)')
    rows = latency_cases((args.controllers or 'qp').split(','),
                         (args.configs or 'controller.yaml').split(','))
    rows = run_latency_axis(rows, args.jobs, args.seed or 0, print_progress)
    if args.json:
        _write_json({'rows': rows}, args.json)
    print(format_latency_table(rows), file=_text_output(args))
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    """Sweep alpha, classify the (W_M, W_C) pairs, draw Figure 7."""
    from .offline.pareto import parse_alphas, plot_front, sweep
    check_output_file(args.json, '--json')
    check_output_file(args.plot, '--plot', image=True)
    if args.out:
        check_output_directory(args.out, '--out', new=True)
    result = sweep(_config(args), parse_alphas(args.alphas), args.jobs, out=args.out)
    if args.json:
        _write_json(result, args.json)
    if args.plot:
        plot_front(result, args.plot)
    print(f"{len(result['points'])} runs, {result['non_dominated_count']} non-dominated; "
          f"closed-form W_M = {result['closed_form']['W_M']:.4f}, "
          f"W_C = {result['closed_form']['W_C']:.2f}", file=_text_output(args))
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    """Time the evaluation and each controller's step in one process (or the live node)."""
    check_output_file(args.json, '--json')
    text = _text_output(args)
    if args.node:
        _check_bench_node(args)
        from .nodes.bench_node import bench_node, format_node_bench
        result = bench_node(args.config, args.rate or BENCH_RATE_HZ,
                            args.duration or BENCH_DURATION_S,
                            controller=args.controller or 'qp', rt=args.rt,
                            goal=bool(args.goal),
                            log=lambda line: print(line, file=text, flush=True))
        print(format_node_bench(result), file=text)
        if args.json:
            _write_json(result, args.json)
        return 0
    _refuse_given(args, ('--rate', '--duration', '--controller', '--rt', '--goal'),
                  'to bench --node only (the offline bench times every controller)')
    from .offline.bench import bench_controllers, bench_evaluation, format_bench
    from .factory import build_constrained_arm
    config = _config(args)
    result = bench_evaluation(build_constrained_arm(config),
                              np.array(config.initial_joint_positions))
    result.update(bench_controllers(config))
    print(format_bench(result), file=text)
    if args.json:
        _write_json(result, args.json)
    return 0


def cmd_demo(args: argparse.Namespace) -> int:
    """Mock + controller in separate processes over DDS, recorded, summarised."""
    from .nodes.demo import run_demo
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
    print(_analysis_summary(result))
    ok = (result['max_abs_error_mm'] is not None and result['joint_limit_violations'] == 0
          and result['speed_limit_violations'] == 0)
    if goal is not None:
        print(_goal_summary(result['goal']))
        ok = ok and result['goal']['code'] == 'SUCCESSFUL'
    return 0 if ok else 1


def _path_goal(path: str, args: argparse.Namespace):
    """Return the goal of the waypoints file ``path`` with the tolerances ``args`` give."""
    from .nodes.send_path import goal_from_waypoints
    from .params.waypoints import read_waypoints
    table = read_waypoints(path)
    tolerances = {name: getattr(args, option, None) or 0.0 for name, option in (
        ('path_tolerance_m', 'path_tolerance'), ('goal_tolerance_m', 'goal_tolerance'),
        ('goal_time_tolerance_s', 'goal_time_tolerance'))}
    return goal_from_waypoints(table.times_s, table.offsets_m,
                               relative=getattr(args, 'relative', True), **tolerances)


def cmd_send_path(args: argparse.Namespace) -> int:
    """Send a waypoints file as a FollowToolPath goal; print its result."""
    from .nodes.send_path import send_path
    check_output_file(args.json, '--json')
    goal = _path_goal(args.file, args)
    text = _text_output(args)
    shown = []

    def feedback(progress: float, error_mm: float) -> None:
        shown.append(True)
        _draw_bar('send-path', progress, f'{100 * progress:3.0f} %  |e| {error_mm:7.3f} mm')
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
        _write_json(result, args.json)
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
    from .nodes.teleop import run_teleop
    if not 0 < args.step <= args.speed <= MAX_TELEOP_SPEED_M_S:
        raise InvalidInput(f'expected 0 < --step <= --speed <= {MAX_TELEOP_SPEED_M_S:g} m/s, '
                           f'got --step {args.step:g}, --speed {args.speed:g}')
    return run_teleop(args.node, args.speed, args.step, MAX_TELEOP_SPEED_M_S)


def cmd_analyze(args: argparse.Namespace) -> int:
    """Recompute a recorded run from its joint states and check what the node published."""
    from .bagtools.analysis import analyze_bag
    check_output_file(args.json, '--json')
    if args.plots:
        check_output_directory(args.plots, '--plots')
    result = analyze_bag(args.bag, args.config)
    if args.plots:
        from .offline.plots import plot_run
        result['plots'] = plot_run(args.bag, args.plots, args.config)
    if args.json:
        _write_json(result, args.json)
    print(_analysis_summary(result), file=_text_output(args))
    if result['failed']:
        print(f"FAILED: {'; '.join(result['failed'])}", file=_text_output(args))
    return 0 if result['complete'] and not result['failed'] else 1


def cmd_replay(args: argparse.Namespace) -> int:
    """Recompute a recording's commands offline and compare them with the recorded ones."""
    from .bagtools.replay import replay_bag
    check_output_file(args.json, '--json')
    result = replay_bag(args.bag, args.config, parse_overrides(args.set))
    if args.json:
        _write_json(result, args.json)
    text = _text_output(args)
    print(f"replayed {result['periods']} periods with {result['controller']} "
          f"(alpha {result['alpha']:g}): max |difference| "
          f"{result['max_abs_difference_rad_s']:.3e} rad/s, rms "
          f"{result['rms_difference_rad_s']:.3e} rad/s (largest recorded command "
          f"{result['max_abs_recorded_rad_s']:.3f} rad/s)" + _skipped_line(result), file=text)
    if result['runs'] > 1:
        print(f"NOTE: the bag holds {result['runs']} runs (tracking began again after lost "
              'joint states); the first one was replayed', file=text)
    if not result['complete']:
        print(f"WARNING: bag incomplete, replayed what could be read: {result['read_error']}",
              file=text)
    if result['commands_not_recorded']:
        print(f"FAILED: {result['commands_not_recorded']} periods' commands (by the metrics) "
              'are not among the recorded command messages: the arm was sent something else',
              file=text)
    return 0 if result['complete'] and not result['commands_not_recorded'] else 1


def cmd_export(args: argparse.Namespace) -> int:
    """Copy a bag and add the arm's /tf, /tf_static and /robot_description (Foxglove)."""
    from .bagtools.export import default_output, export_bag
    from .resources import foxglove_layout_path
    out = args.out or str(default_output(args.bag))
    check_output_directory(out, '--out', new=True)
    result = export_bag(args.bag, out, args.config)
    print(f"{result['messages_copied']} messages copied and {result['tf_messages']} /tf "
          f"messages added ({len(result['frames'])} frames) in {result['bag']}; open it in "
          f'Foxglove with the layout {foxglove_layout_path()}')
    if not result['complete']:
        print(f"WARNING: bag incomplete, exported what could be read: {result['read_error']}")
    return 0 if result['complete'] else 1


def cmd_view(args: argparse.Namespace) -> int:
    """Serve a recorded run in the browser on 127.0.0.1 until Ctrl-C."""
    from .bagtools.view import load_run_scene, serve
    if not 0 < args.port < 65536:
        raise InvalidInput(f'--port must be in 1..65535, got {args.port}')
    run = load_run_scene(args.bag, args.config)
    try:
        serve(run, args.port)
    except KeyboardInterrupt:                 # Ctrl-C or SIGTERM: the way a view ends
        print('view: stopped', file=sys.stderr)
    return 0


def _skipped_line(r: dict) -> str:
    skipped = r.get('skipped') or {}
    return ('\nskipped: ' + ', '.join(f"{n} {k.replace('_', ' ')}"
                                      for k, n in skipped.items())) if skipped else ''


def _refuse_given(args: argparse.Namespace, options: Iterable[str], why: str) -> None:
    """Refuse those of ``options`` (``'--rate'``) given on the command line, saying ``why``."""
    given = [option for option in options if getattr(args, _dest(option)) is not None]
    if given:
        raise InvalidInput(f'{", ".join(given)} {"applies" if len(given) == 1 else "apply"} '
                           f'{why}')


def _check_bench_node(args: argparse.Namespace) -> None:
    if args.set:
        raise InvalidInput('bench --node does not apply --set (it runs the QP at --rate for '
                           '--duration); put the parameters in a --config file')
    duration = BENCH_DURATION_S if args.duration is None else args.duration
    if not 0 < duration < float('inf'):
        raise InvalidInput(f'--duration must be a number of seconds > 0, got {duration:g}')
    if duration > MAX_BENCH_DURATION_S:
        raise InvalidInput(f'--duration must be at most {MAX_BENCH_DURATION_S:g} s, got '
                           f'{duration:g}')
    rate, hi = BENCH_RATE_HZ if args.rate is None else args.rate, SPECS['rate_hz'].hi
    if not 0 < rate <= hi:
        raise InvalidInput(f'--rate must be in (0, {hi:g}] Hz, got {rate:g}')
    if args.config:
        load_config(args.config)


def _analysis_summary(r: dict) -> str:
    st = r['step_time_ms']
    rate = r['command_rate_hz']
    lines = [
        f"run of {r['duration_s']:.1f} s, {r['samples']} joint states, {r['commands']} commands"
        + (f' at {rate:.1f} Hz (period jitter {r["command_period_jitter_ms"]:.3f} ms)'
           if rate else ''),
        f"W_M = {r['W_M']:.4f}  W_C = {r['W_C']:.2f}  (recomputed from the joint states)"
        + (f"; {r['runs']} runs (tracking began again after lost joint states; each run's "
           'constraint is measured from its own start)' if r.get('runs', 1) > 1 else ''),
        (f"max |e| = {r['max_abs_error_mm']:.3f} mm, rms per axis "
         f"{', '.join(f'{v:.3f}' for v in r['error_rms_mm'])} mm"
         if r['max_abs_error_mm'] is not None else 'max |e|: no tracking error could be '
         'computed'),
        f"max |n.v_C| = {r['max_constraint_velocity_mm_s']:.3e} mm/s (joint velocities), "
        f"{r['max_constraint_velocity_fd_mm_s']:.3e} mm/s (position differences)",
        f"joint-limit violations {r['joint_limit_violations']}, speed-limit violations "
        f"{r['speed_limit_violations']}, non-finite commands {r['non_finite_commands']}, "
        f"acceleration violations {r['acceleration_violations']}, QP fallbacks "
        f"{r['fallbacks']}",
    ]
    if st['median'] is not None:
        lines.append(f"step time {st['median']:.3f} / {st['p99']:.3f} / {st['max']:.3f} ms "
                     '(median / p99 / max)')
    d = r['disagreement']
    lines.append(f"node vs recomputation: tool {d['tool_position_mm']:.2e} mm, w_M "
                 f"{d['w_M_relative']:.1e}, w_C {d['w_C_relative']:.1e} (relative)")
    for goal in r.get('goals', ()):
        g = goal['recomputed']
        lines.append(
            f"goal {goal['goal_id'][:8]}: code {goal['error_code']} {goal['error_string']}; "
            f"max |e| {g['max_error_mm']:.3f} mm, rms {g['rms_error_mm']:.3f} mm, max |g| "
            f"{g['max_constraint_error_mm']:.4f} mm, W_M {g['W_M']:.4f}, W_C {g['W_C']:.2f} "
            f"(recomputed; the result's within {goal['agreement'] * 100:.2f} %)")
    if 'bag' in r:
        lines.append(f"bag: {r['bag']}")
    if not r.get('complete', True):
        lines.append(f"WARNING: bag incomplete, analysed what could be read: {r['read_error']}")
    return '\n'.join(lines) + _skipped_line(r)


def _plain_summary(summary: dict) -> str:
    st = summary['step_time_ms']
    return (f"{summary['controller']} alpha={summary['alpha']:g} ({summary['scaling']}, "
            f"T={summary['dt_s']:g} s, {summary['steps']} steps): "
            f"W_M={summary['W_M']:.4f} W_C={summary['W_C']:.2f} "
            f"max|e|={summary['max_abs_error_mm']:.3f} mm "
            f"max|n.v_C|={summary['max_constraint_velocity_mm_s']:.2e} mm/s "
            f"joint-limit violations={summary['joint_limit_violations']} "
            f"speed-limit violations={summary['speed_limit_violations']} "
            f"fallbacks={summary['fallbacks']} "
            f"fallback switches={summary['fallback_switches']} "
            f"step {st['median']:.3f}/{st['p99']:.3f}/{st['max']:.3f} ms (median/p99/max)")


def _draw_bar(label: str, fraction: float, text: str) -> None:
    """Draw ``label [####....] text`` over the line on stderr (``fraction`` in 0..1)."""
    width = 30
    filled = int(width * min(max(fraction, 0.0), 1.0))
    sys.stderr.write(f'\r{label} [{"#" * filled}{"." * (width - filled)}] {text}')
    sys.stderr.flush()


def _progress_bar(label: str) -> Callable[[int, int], None]:
    def show(done: int, total: int) -> None:
        if done % 50 and done != total:
            return
        _draw_bar(label, done / total, f'{done}/{total}')
        if done == total:
            sys.stderr.write('\n')
    return show


def _add_config_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument('--config', help='ROS 2 parameter YAML (controller_node section); '
                        'default: the built-in defaults of config/controller.yaml')
    parser.add_argument('--set', action='append', metavar='KEY=VALUE',
                        help='override one parameter (YAML value), repeatable')


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f'expected a whole number >= 1, got {shown(text)}') from None
    if value < 1:
        raise argparse.ArgumentTypeError(f'expected a whole number >= 1, got {shown(text)}')
    return value


def _ranged(spec: ParameterSpec, unit: str = ''):
    """Return an argparse type: a number of ``spec``'s kind within its range [lo, hi]."""
    kind = int if isinstance(spec.default, int) else float
    lo, hi = (str(int(v)) if kind is int else f'{v:g}' for v in (spec.lo, spec.hi))
    expected = f'{"a whole number" if kind is int else "a number"} in [{lo}, {hi}]{unit}'

    def parse(text: str):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f'expected {expected}, got {shown(text)}') from None
        if not (math.isfinite(value) and spec.lo <= value <= spec.hi):
            raise argparse.ArgumentTypeError(f'expected {expected}, got {shown(text)}')
        return value
    return parse


def _add_timing_options(parser: argparse.ArgumentParser) -> None:
    # the mock's own ranges: an offline plant takes what mock_baxter takes
    parser.add_argument('--publish-rate', type=_ranged(MOCK_SPECS['publish_rate_hz'], ' Hz'),
                        help="plant's joint-state rate [Hz] (default 100)")
    parser.add_argument('--latency', type=_ranged(MOCK_SPECS['latency'], ' s'),
                        help='joint-state transport latency [s] (default 0.002)')
    parser.add_argument('--jitter', type=_ranged(MOCK_SPECS['jitter'], ' s'),
                        help='extra random latency, uniform in [0, J] [s] (default 0)')
    parser.add_argument('--command-latency', type=_ranged(MOCK_SPECS['command_latency'], ' s'),
                        help='command delivery delay to the plant [s] (default 0; the '
                        "controller's estimate of it is --set command_latency=...)")
    parser.add_argument('--command-jitter', type=_ranged(MOCK_SPECS['command_jitter'], ' s'),
                        help='extra random command delay, uniform in [0, J] [s] (default 0; '
                        'order kept)')
    parser.add_argument('--seed', type=_ranged(MOCK_SPECS['seed']),
                        help='random seed (default 0)')


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser of ``baxter_ctrl``."""
    parser = argparse.ArgumentParser(
        prog='baxter_ctrl', description='Constrained-chain trajectory tracking for Baxter: '
        'inspect poses, simulate, sweep alpha, benchmark.')
    sub = parser.add_subparsers(dest='command', required=True)

    p = sub.add_parser('inspect', help='w_M, w_C, gradients and Jacobians at one pose')
    p.add_argument('--q', required=True, help='7 joint angles [rad], comma-separated')
    p.add_argument('--json', action='store_true', help='print one JSON object')
    _add_config_options(p)
    p.set_defaults(handler=cmd_inspect)

    p = sub.add_parser('simulate', help='kinematic simulation theta <- theta + theta_dot T')
    p.add_argument('--controller', choices=('closed_form', 'qp', 'sqp'))
    p.add_argument('--json', metavar='FILE', help="write the report as JSON ('-': stdout)")
    p.add_argument('--bag', metavar='DIR', help='also record the run as a rosbag2 MCAP bag')
    p.add_argument('--plant', choices=SIMULATION_PLANTS,
                   default=SYNCHRONOUS, help="synchronous: the paper's theta += theta_dot "
                   'T; kinematic / dynamic: the live loop against a plant on its own clock')
    _add_config_options(p)
    _add_timing_options(p)
    p.set_defaults(handler=cmd_simulate)

    p = sub.add_parser('robustness', help='both controllers x two configs x three plants: '
                       'errors and constraint figures from the states reached')
    p.add_argument('--axis', choices=('plants', 'latency'), default='plants',
                   help='plants: controllers x configs x plants (default); latency: the QP '
                   'at 100 and 500 Hz, joint states 3 periods + up to 2 ms late, commands '
                   'at once or 1 period + up to 2 ms late, kinematic and dynamic plants')
    p.add_argument('--controllers', help='default closed_form,qp (latency axis: qp)')
    p.add_argument('--configs', help="parameter files (names in the package's config/ or "
                   'paths; default controller.yaml,paper.yaml, latency axis: controller.yaml)')
    p.add_argument('--plants', help='default ' + ','.join(SIMULATION_PLANTS))
    p.add_argument('--jobs', type=_positive_int, default=os.cpu_count() or 1,
                   help='parallel processes (default: cores)')
    p.add_argument('--json', metavar='FILE', help="write the rows as JSON ('-': stdout)")
    p.add_argument('--out', metavar='DIR', help='also keep the runs as a study directory '
                   '(results.parquet; baxter_ctrl study-report)')
    _add_timing_options(p)
    p.set_defaults(handler=cmd_robustness)

    p = sub.add_parser('sweep', help='one QP simulation per alpha; the Pareto front')
    p.add_argument('--alphas', default='0:1:0.01', help='START:STOP:STEP (default 0:1:0.01)')
    p.add_argument('--jobs', type=_positive_int, default=None,
                   help='parallel processes (default: cores; at most one per run)')
    p.add_argument('--json', metavar='FILE')
    p.add_argument('--plot', metavar='FILE.png')
    p.add_argument('--out', metavar='DIR', help='also keep the runs as a study directory '
                   '(results.parquet; baxter_ctrl study-report)')
    _add_config_options(p)
    p.set_defaults(handler=cmd_sweep)

    from .offline.study.commands import add_parsers
    add_parsers(sub)

    p = sub.add_parser('bench', help='time evaluation and controller steps')
    p.add_argument('--json', metavar='FILE')
    p.add_argument('--node', action='store_true', help='time the live controller_node (QP) '
                   'against mock_baxter in another process instead')
    p.add_argument('--rate', type=float, help=f'--node: control rate [Hz] (default '
                   f'{BENCH_RATE_HZ:g})')
    p.add_argument('--duration', type=float, help=f'--node: measured time [s] (default '
                   f'{BENCH_DURATION_S:g})')
    p.add_argument('--controller', choices=('closed_form', 'qp'), help='--node: the '
                   'controller to run (default qp)')
    p.add_argument('--rt', action=argparse.BooleanOptionalAction, default=None,
                   help='--node: the controller and the floor under SCHED_FIFO (--rt, at '
                   "the config's thread_priority or 40; the mock as its section says, "
                   'normal by default) or all on the normal scheduler (--no-rt); default: '
                   "the config's")
    p.add_argument('--goal', action='store_true', default=None, help='--node: a '
                   'FollowToolPath goal over the second half; the step with it and without')
    _add_config_options(p)
    p.set_defaults(handler=cmd_bench)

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

    p = sub.add_parser('analyze', help='recompute and check a recorded run')
    p.add_argument('bag', metavar='BAG', help='rosbag2 directory')
    p.add_argument('--config', help="settings of the run (default: the bag's parameters.yaml)")
    p.add_argument('--json', metavar='FILE')
    p.add_argument('--plots', metavar='DIR', help='write the paper-style figures as PNG')
    p.set_defaults(handler=cmd_analyze)

    p = sub.add_parser('replay', help="a recording's joint states through a controller")
    p.add_argument('bag', metavar='BAG', help='rosbag2 directory')
    p.add_argument('--json', metavar='FILE')
    _add_config_options(p)
    p.set_defaults(handler=cmd_replay)

    p = sub.add_parser('export', help='a copy of a bag with /tf of the arm, for Foxglove')
    p.add_argument('bag', metavar='BAG', help='rosbag2 directory')
    p.add_argument('--out', metavar='DIR', help='new bag directory (default BAG_tf)')
    p.add_argument('--config', help="settings of the run (default: the bag's parameters.yaml)")
    p.set_defaults(handler=cmd_export)

    p = sub.add_parser('view', help='a recorded run in the browser (127.0.0.1 only)')
    p.add_argument('bag', metavar='BAG', help='rosbag2 directory')
    p.add_argument('--port', type=int, default=8080, help='port on 127.0.0.1 (default 8080)')
    p.add_argument('--config', help="settings of the run (default: the bag's parameters.yaml)")
    p.set_defaults(handler=cmd_view)
    return parser


def _interrupt(signum, frame):
    raise KeyboardInterrupt(signal.Signals(signum).name)


def _attach_negative_values(argv: list[str]) -> list[str]:
    """Write ``--q -0.3,...`` as ``--q=-0.3,...``: argparse reads '-0.3,...' as an option."""
    out: list[str] = []
    for arg in argv:
        if out and out[-1] == '--q' and re.match(r'-[0-9.]', arg):
            out[-1] = f'--q={arg}'
        else:
            out.append(arg)
    return out


def _what_was_recorded(args: argparse.Namespace) -> str:
    if args.command in ('study', 'sweep', 'robustness') and getattr(args, 'out', None):
        from .offline.study.store import load_results
        try:
            done = len(load_results(args.out))
        except Exception:    # noqa: B902 - a part being written when it stopped
            done = 0
        if done and args.command == 'study':
            return (f'{done} finished runs are kept in {args.out} (baxter_ctrl study '
                    '--resume finishes it)')
        if done:
            return f'{done} finished runs are kept in {args.out}'
    bag = getattr(args, 'bag', None) if args.command in ('simulate', 'demo') else None
    if bag and (Path(bag) / 'metadata.yaml').is_file():
        return f'what was recorded is closed and readable: {bag}'
    if bag and Path(bag).is_dir():
        return f'{bag} holds what was recorded (not closed; analyze reads it)'
    return 'nothing was recorded'


def main(argv: list[str] | None = None) -> int:
    """Entry point of the console script."""
    parser = build_parser()
    try:
        try:
            args = parser.parse_args(_attach_negative_values(sys.argv[1:] if argv is None
                                                             else argv))
        except SystemExit:             # --help or a usage error, printed: into a closed pipe?
            sys.stdout.flush()
            raise
    except BrokenPipeError:
        return _reader_gone()
    # SIGTERM ends a run like Ctrl-C: clean-up (bags closed, nodes stopped) still happens
    signal.signal(signal.SIGTERM, _interrupt)
    try:
        status = args.handler(args)
        sys.stdout.flush()
        return status
    except BaxterCtrlError as exc:
        print(f'baxter_ctrl: error: {exc}', file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f'baxter_ctrl: interrupted; {_what_was_recorded(args)}', file=sys.stderr)
        return 130
    except BrokenPipeError:
        return _reader_gone()


def _reader_gone() -> int:
    """Stop quietly, as a filter killed by SIGPIPE does: the reader went away (`| head`)."""
    os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    return 128 + signal.SIGPIPE


if __name__ == '__main__':
    sys.exit(main())
