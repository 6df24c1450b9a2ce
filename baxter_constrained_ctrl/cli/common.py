"""What the sub-commands of ``baxter_ctrl`` share: options, their checks, where output goes."""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
import sys
from typing import Callable, Iterable

from ..errors import InvalidInput, shown
from ..params import ControllerConfig, load_config, MOCK_SPECS, ParameterSpec, parse_overrides

Handler = Callable[[argparse.Namespace], int]
TIMING_OPTIONS = {'--publish-rate': 'publish_rate_hz', '--latency': 'latency_s',

                  '--jitter': 'jitter_s', '--command-latency': 'command_latency_s',

                  '--command-jitter': 'command_jitter_s', '--seed': 'seed'}

"""The plant timing options and the `PlantTiming` fields they set."""


def config_of(args: argparse.Namespace) -> ControllerConfig:
    overrides = parse_overrides(getattr(args, 'set', None))
    if getattr(args, 'controller', None):
        overrides['controller'] = args.controller
    return load_config(args.config, overrides)


def write_json(data: dict, path: str | None) -> None:
    text = json.dumps(data, indent=2)
    if path in (None, '-'):
        print(text)
    else:
        Path(path).write_text(text + '\n')


def dest(option: str) -> str:
    """Return the attribute argparse keeps ``option`` (``--publish-rate``) in."""
    return option.lstrip('-').replace('-', '_')


def text_output(args: argparse.Namespace):
    """Where the lines for a reader go: stdout, or stderr while stdout carries JSON."""
    return sys.stderr if getattr(args, 'json', None) == '-' else sys.stdout


def plant_timing(args: argparse.Namespace):
    from ..offline.closed_loop import PlantTiming
    given = {name: getattr(args, dest(option)) for option, name in TIMING_OPTIONS.items()}
    return PlantTiming(**{k: v for k, v in given.items() if v is not None})


def refuse_given(args: argparse.Namespace, options: Iterable[str], why: str) -> None:
    """Refuse those of ``options`` (``'--rate'``) given on the command line, saying ``why``."""
    given = [option for option in options if getattr(args, dest(option)) is not None]
    if given:
        raise InvalidInput(f'{", ".join(given)} {"applies" if len(given) == 1 else "apply"} '
                           f'{why}')


def draw_bar(label: str, fraction: float, text: str) -> None:
    """Draw ``label [####....] text`` over the line on stderr (``fraction`` in 0..1)."""
    width = 30
    filled = int(width * min(max(fraction, 0.0), 1.0))
    sys.stderr.write(f'\r{label} [{"#" * filled}{"." * (width - filled)}] {text}')
    sys.stderr.flush()


def progress_bar(label: str) -> Callable[[int, int], None]:
    def show(done: int, total: int) -> None:
        if done % 50 and done != total:
            return
        draw_bar(label, done / total, f'{done}/{total}')
        if done == total:
            sys.stderr.write('\n')
    return show


def add_config_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument('--config', help='ROS 2 parameter YAML (controller_node section); '
                        'default: the built-in defaults of config/controller.yaml')
    parser.add_argument('--set', action='append', metavar='KEY=VALUE',
                        help='override one parameter (YAML value), repeatable')


def positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f'expected a whole number >= 1, got {shown(text)}') from None
    if value < 1:
        raise argparse.ArgumentTypeError(f'expected a whole number >= 1, got {shown(text)}')
    return value


def ranged(spec: ParameterSpec, unit: str = ''):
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


def add_timing_options(parser: argparse.ArgumentParser) -> None:
    # the mock's own ranges: an offline plant takes what mock_baxter takes
    parser.add_argument('--publish-rate', type=ranged(MOCK_SPECS['publish_rate_hz'], ' Hz'),
                        help="plant's joint-state rate [Hz] (default 100)")
    parser.add_argument('--latency', type=ranged(MOCK_SPECS['latency'], ' s'),
                        help='joint-state transport latency [s] (default 0.002)')
    parser.add_argument('--jitter', type=ranged(MOCK_SPECS['jitter'], ' s'),
                        help='extra random latency, uniform in [0, J] [s] (default 0)')
    parser.add_argument('--command-latency', type=ranged(MOCK_SPECS['command_latency'], ' s'),
                        help='command delivery delay to the plant [s] (default 0; the '
                        "controller's estimate of it is --set command_latency=...)")
    parser.add_argument('--command-jitter', type=ranged(MOCK_SPECS['command_jitter'], ' s'),
                        help='extra random command delay, uniform in [0, J] [s] (default 0; '
                        'order kept)')
    parser.add_argument('--seed', type=ranged(MOCK_SPECS['seed']),
                        help='random seed (default 0)')
