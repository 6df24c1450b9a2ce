"""The sub-commands on recorded runs: analyze, replay, export and view."""

from __future__ import annotations

import argparse
import sys

from .common import add_config_options, text_output, write_json
from ..errors import InvalidInput
from ..outputs import check_output_directory, check_output_file
from ..params import parse_overrides


def cmd_analyze(args: argparse.Namespace) -> int:
    """Recompute a recorded run from its joint states and check what the node published."""
    from ..bagtools.analysis import analyze_bag
    check_output_file(args.json, '--json')
    if args.plots:
        check_output_directory(args.plots, '--plots')
    result = analyze_bag(args.bag, args.config)
    if args.plots:
        from ..offline.plots import plot_run
        result['plots'] = plot_run(args.bag, args.plots, args.config)
    if args.json:
        write_json(result, args.json)
    print(analysis_summary(result), file=text_output(args))
    if result['failed']:
        print(f"FAILED: {'; '.join(result['failed'])}", file=text_output(args))
    return 0 if result['complete'] and not result['failed'] else 1


def cmd_replay(args: argparse.Namespace) -> int:
    """Recompute a recording's commands offline and compare them with the recorded ones."""
    from ..bagtools.replay import replay_bag
    check_output_file(args.json, '--json')
    result = replay_bag(args.bag, args.config, parse_overrides(args.set))
    if args.json:
        write_json(result, args.json)
    text = text_output(args)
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
    from ..bagtools.export import default_output, export_bag
    from ..resources import foxglove_layout_path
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
    from ..bagtools.view import load_run_scene, serve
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


def analysis_summary(r: dict) -> str:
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


def add_parsers(sub) -> None:
    """Add analyze, replay, export and view to ``sub`` (argparse's sub-parsers)."""
    p = sub.add_parser('analyze', help='recompute and check a recorded run')
    p.add_argument('bag', metavar='BAG', help='rosbag2 directory')
    p.add_argument('--config', help="settings of the run (default: the bag's parameters.yaml)")
    p.add_argument('--json', metavar='FILE')
    p.add_argument('--plots', metavar='DIR', help='write the paper-style figures as PNG')
    p.set_defaults(handler=cmd_analyze)

    p = sub.add_parser('replay', help="a recording's joint states through a controller")
    p.add_argument('bag', metavar='BAG', help='rosbag2 directory')
    p.add_argument('--json', metavar='FILE')
    add_config_options(p)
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
