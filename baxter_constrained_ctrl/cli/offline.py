"""The offline sub-commands: inspect, simulate, robustness, sweep and bench."""

from __future__ import annotations

import argparse
import json
import os
import sys

import numpy as np

from .common import (add_config_options, add_timing_options, config_of, plant_timing,
                     positive_int, progress_bar, refuse_given, text_output, TIMING_OPTIONS,
                     write_json)
from ..errors import InvalidInput, shown
from ..interface import SIMULATION_PLANTS, SYNCHRONOUS
from ..outputs import check_output_directory, check_output_file
from ..params import ControllerConfig, load_config, SPECS

BENCH_RATE_HZ, BENCH_DURATION_S = 500.0, 20.0
"""bench --node's defaults: control rate [Hz] and measured time [s]."""
MAX_BENCH_DURATION_S = 3600.0


def _parse_q(text: str) -> np.ndarray:
    try:
        values = [float(x) for x in text.split(',')]
    except ValueError:
        raise InvalidInput(f'--q expects 7 comma-separated angles [rad], got '
                           f'{shown(text)}') from None
    return np.array(values)


def _check_joint_limits(config: ControllerConfig, q: np.ndarray) -> None:
    from ..model.kinematics import ArmModel
    ArmModel(joint_names=tuple(config.joints)).check_within_limits(q, '--q')


def cmd_inspect(args: argparse.Namespace) -> int:
    """Print the section 3 figures at one pose."""
    from ..offline.inspect_pose import format_report, inspect_pose
    config, q = config_of(args), _parse_q(args.q)
    _check_joint_limits(config, q)
    report = inspect_pose(config, q)
    print(json.dumps(report, indent=2) if args.json else format_report(report))
    return 0


def cmd_simulate(args: argparse.Namespace) -> int:
    """Run the paper's kinematic simulation and print its report."""
    from ..offline.simulation import control_steps, simulate
    check_output_file(args.json, '--json')
    if args.bag:
        check_output_directory(args.bag, '--bag', new=True)
    if args.plant == SYNCHRONOUS:
        refuse_given(args, TIMING_OPTIONS, 'to --plant kinematic or dynamic only (the '
                     'synchronous plant moves in step with the controller)')
    config = config_of(args)
    control_steps(config)
    progress = progress_bar('simulate') if sys.stderr.isatty() else None
    if args.plant == SYNCHRONOUS:
        report = simulate(config, keep_records=bool(args.bag), progress=progress)
    else:
        from ..offline.closed_loop import simulate_plant
        report = simulate_plant(config, plant=args.plant, timing=plant_timing(args),
                                keep_records=bool(args.bag), progress=progress)
    if args.bag:
        from ..bagtools.recording import write_simulation_bag
        write_simulation_bag(args.bag, config, report)
    summary = report.summary()
    if args.json:
        write_json(summary, args.json)
    text = text_output(args)
    print(_plain_summary(summary), file=text)
    if summary['tracking_lost']:
        print(f"tracking lost: {summary['tracking_lost']}", file=text)
    return 1 if summary['tracking_lost'] else 0


def cmd_robustness(args: argparse.Namespace) -> int:
    """Run the controllers x configurations x plants matrix and print one table."""
    from ..offline.robustness import cases, format_table, print_progress, run_matrix
    check_output_file(args.json, '--json')
    if args.axis == 'latency':
        return _robustness_latency(args)
    matrix = cases((args.controllers or 'closed_form,qp').split(','),
                   (args.configs or 'controller.yaml,paper.yaml').split(','),
                   (args.plants or ','.join(SIMULATION_PLANTS)).split(','))
    if args.out:
        check_output_directory(args.out, '--out', new=True)
    rows = run_matrix(matrix, args.jobs, plant_timing(args), print_progress, out=args.out)
    if args.json:
        write_json({'rows': rows}, args.json)
    print(format_table(rows), file=text_output(args))
    return 0


def _robustness_latency(args: argparse.Namespace) -> int:
    """Run the latency axis: its rows set their own timing and plants, keep no study."""
    from ..offline.robustness import (format_latency_table, latency_cases, print_progress,
                                      run_latency_axis)
    refuse_given(args, [o for o in TIMING_OPTIONS if o != '--seed'] + ['--plants', '--out'],
                 "to the plants axis only (the latency axis sets its rows' timing and "
                 'plants, and keeps no study directory)')
    rows = latency_cases((args.controllers or 'qp').split(','),
                         (args.configs or 'controller.yaml').split(','))
    rows = run_latency_axis(rows, args.jobs, args.seed or 0, print_progress)
    if args.json:
        write_json({'rows': rows}, args.json)
    print(format_latency_table(rows), file=text_output(args))
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    """Sweep alpha, classify the (W_M, W_C) pairs, draw Figure 7."""
    from ..offline.pareto import parse_alphas, plot_front, sweep
    check_output_file(args.json, '--json')
    check_output_file(args.plot, '--plot', image=True)
    if args.out:
        check_output_directory(args.out, '--out', new=True)
    result = sweep(config_of(args), parse_alphas(args.alphas), args.jobs, out=args.out)
    if args.json:
        write_json(result, args.json)
    if args.plot:
        plot_front(result, args.plot)
    print(f"{len(result['points'])} runs, {result['non_dominated_count']} non-dominated; "
          f"closed-form W_M = {result['closed_form']['W_M']:.4f}, "
          f"W_C = {result['closed_form']['W_C']:.2f}", file=text_output(args))
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    """Time the evaluation and each controller's step in one process (or the live node)."""
    check_output_file(args.json, '--json')
    text = text_output(args)
    if args.node:
        _check_bench_node(args)
        from ..nodes.bench_node import bench_node, format_node_bench
        result = bench_node(args.config, args.rate or BENCH_RATE_HZ,
                            args.duration or BENCH_DURATION_S,
                            controller=args.controller or 'qp', rt=args.rt,
                            goal=bool(args.goal),
                            log=lambda line: print(line, file=text, flush=True))
        print(format_node_bench(result), file=text)
        if args.json:
            write_json(result, args.json)
        return 0
    refuse_given(args, ('--rate', '--duration', '--controller', '--rt', '--goal'),
                 'to bench --node only (the offline bench times every controller)')
    from ..offline.bench import bench_controllers, bench_evaluation, format_bench
    from ..factory import build_constrained_arm
    config = config_of(args)
    result = bench_evaluation(build_constrained_arm(config),
                              np.array(config.initial_joint_positions))
    result.update(bench_controllers(config))
    print(format_bench(result), file=text)
    if args.json:
        write_json(result, args.json)
    return 0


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


def add_parsers(sub) -> None:
    """Add inspect, simulate, robustness and sweep to ``sub`` (argparse's sub-parsers)."""
    p = sub.add_parser('inspect', help='w_M, w_C, gradients and Jacobians at one pose')
    p.add_argument('--q', required=True, help='7 joint angles [rad], comma-separated')
    p.add_argument('--json', action='store_true', help='print one JSON object')
    add_config_options(p)
    p.set_defaults(handler=cmd_inspect)

    p = sub.add_parser('simulate', help='kinematic simulation theta <- theta + theta_dot T')
    p.add_argument('--controller', choices=('closed_form', 'qp', 'sqp'))
    p.add_argument('--json', metavar='FILE', help="write the report as JSON ('-': stdout)")
    p.add_argument('--bag', metavar='DIR', help='also record the run as a rosbag2 MCAP bag')
    p.add_argument('--plant', choices=SIMULATION_PLANTS,
                   default=SYNCHRONOUS, help="synchronous: the paper's theta += theta_dot "
                   'T; kinematic / dynamic: the live loop against a plant on its own clock')
    add_config_options(p)
    add_timing_options(p)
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
    p.add_argument('--jobs', type=positive_int, default=os.cpu_count() or 1,
                   help='parallel processes (default: cores)')
    p.add_argument('--json', metavar='FILE', help="write the rows as JSON ('-': stdout)")
    p.add_argument('--out', metavar='DIR', help='also keep the runs as a study directory '
                   '(results.parquet; baxter_ctrl study-report)')
    add_timing_options(p)
    p.set_defaults(handler=cmd_robustness)

    p = sub.add_parser('sweep', help='one QP simulation per alpha; the Pareto front')
    p.add_argument('--alphas', default='0:1:0.01', help='START:STOP:STEP (default 0:1:0.01)')
    p.add_argument('--jobs', type=positive_int, default=None,
                   help='parallel processes (default: cores; at most one per run)')
    p.add_argument('--json', metavar='FILE')
    p.add_argument('--plot', metavar='FILE.png')
    p.add_argument('--out', metavar='DIR', help='also keep the runs as a study directory '
                   '(results.parquet; baxter_ctrl study-report)')
    add_config_options(p)
    p.set_defaults(handler=cmd_sweep)


def add_bench_parser(sub) -> None:
    """Add bench to ``sub``."""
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
    add_config_options(p)
    p.set_defaults(handler=cmd_bench)
