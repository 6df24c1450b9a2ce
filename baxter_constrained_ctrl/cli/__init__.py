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
import os
from pathlib import Path
import re
import signal
import sys

from . import bags, offline, tasks
from ..errors import BaxterCtrlError


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser of ``baxter_ctrl``."""
    parser = argparse.ArgumentParser(
        prog='baxter_ctrl', description='Constrained-chain trajectory tracking for Baxter: '
        'inspect poses, simulate, sweep alpha, benchmark.')
    sub = parser.add_subparsers(dest='command', required=True)

    offline.add_parsers(sub)
    from ..offline.study.commands import add_parsers
    add_parsers(sub)
    offline.add_bench_parser(sub)
    tasks.add_parsers(sub)
    bags.add_parsers(sub)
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
        from ..offline.study.store import load_results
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


__all__ = ['build_parser', 'main']
