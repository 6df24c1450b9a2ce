"""
Shared helpers of the tests: the paper pose, random poses, central differences, waits.

Also the two ways a user's bad input must be refused: by ``baxter_ctrl`` (`cli_refuses`,
in this process) and by a node started as its own process (`node_refuses`); both check
the one-line message and record a row of the reliability table.
"""

from __future__ import annotations

import os
from pathlib import Path
import re
import shutil
import subprocess
import sys
import time
from typing import Callable

from baxter_constrained_ctrl import cli
from baxter_constrained_ctrl.params import load_config, MOCK_SPECS, PAPER_THETA0
import numpy as np

THETA0 = np.array(PAPER_THETA0)
ROOT = Path(__file__).resolve().parent.parent
BAGS = ROOT / 'bags'
NODE_MODULES = {'controller_node': 'baxter_constrained_ctrl.nodes.controller_node',
                'mock_baxter': 'baxter_constrained_ctrl.nodes.mock_baxter'}
ARM_LAG = {'kinematic': {},
           'dynamic': {'command_latency': MOCK_SPECS['servo_time_constant'].default}}
"""
The controller's estimate of each plant's lag (its ``command_latency``): none for the
kinematic arm; the dynamic arm's velocity servos lag the mock's ``servo_time_constant``
(30 ms), and a first-order lag acts as a delay of its time constant
(doc/tasks.md, "An arm whose servos lag").
"""

CAMPAIGN: list[dict] = []
"""The reliability table's rows of this test run (written out by conftest.py)."""


def record_row(scenario: str, tries: int, required: str, seen: str) -> None:
    """Add one row to the reliability table: what was tried, required and seen."""
    CAMPAIGN.append({'scenario': scenario, 'tries': tries, 'required': required,
                     'seen': seen})


def random_configurations(arm, count: int, seed: int = 0, margin: float = 0.0) -> np.ndarray:
    """``count`` uniform configurations within the arm's angle limits (minus ``margin``)."""
    rng = np.random.default_rng(seed)
    return rng.uniform(arm.lower_limits_rad + margin, arm.upper_limits_rad - margin,
                       size=(count, arm.n))


def central_difference(f, q: np.ndarray, step: float = 1e-6) -> np.ndarray:
    """
    Central differences of ``f`` (scalar or array valued) w.r.t. every entry of ``q``.

    Returns shape ``f(q).shape + (n,)``.
    """
    columns = []
    for i in range(q.size):
        dq = np.zeros(q.size)
        dq[i] = step
        columns.append((np.asarray(f(q + dq)) - np.asarray(f(q - dq))) / (2 * step))
    return np.stack(columns, axis=-1)


def default_config(**overrides):
    """Return the built-in defaults with ``overrides`` applied."""
    return load_config(None, overrides)


def wait_until(predicate: Callable[[], object], timeout: float,
               what: str | Callable[[], str] = 'the condition',
               step: Callable[[], None] | None = None, poll_s: float = 0.05) -> float:
    """
    Call ``step()`` (default: sleep ``poll_s`` [s]) until ``predicate()`` is true.

    Returns the monotonic time [s] at which it was; fails the test, naming ``what`` (a
    text, or a function giving one when it fails: a log's last lines), once ``timeout``
    [s] have passed without it. The tests wait on what they need this way, never for a
    fixed time.
    """
    end = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > end:
            raise AssertionError(f'waited {timeout:g} s for '
                                 f'{what() if callable(what) else what}, in vain')
        if step is None:
            time.sleep(poll_s)
        else:
            step()
    return time.monotonic()


def cli_refuses(capsys, args, message: str, status: int = 2) -> str:
    """Run ``baxter_ctrl args`` in-process; check the status and the one-line message."""
    assert cli.main(list(args)) == status
    err = capsys.readouterr().err
    assert message in err, err
    assert 'Traceback' not in err
    tmp = re.compile(r'/tmp/pytest-of-[^/\s]+/pytest-\d+/[^/\s]+')
    shown = tmp.sub('<tmp>', ' '.join(str(a) for a in args))
    said = tmp.sub('<tmp>', err.strip().splitlines()[-1]).replace('|', '/')
    record_row(f'`baxter_ctrl {shown[:70]}`', 1, 'one clear line, non-zero exit, no '
               'traceback, no work done', f'exit {status}: "{said[:100]}"')
    return err


def must_not_run(*_, **__):
    """Stand in for the work a refused command must never start."""
    raise AssertionError('the work started before the input was checked')


def node_refuses(node: str, args, message: str, tmp_path=None) -> None:
    """Start ``node --ros-args args`` as its own process: exit 2 and one line naming it."""
    done = subprocess.run([sys.executable, '-m', NODE_MODULES[node], '--ros-args', *args],
                          capture_output=True, text=True, timeout=120, env=dict(os.environ))
    err = done.stderr.strip()
    assert done.returncode == 2, err
    assert f'{node}: refusing to start: ' in err and message in err, err
    assert 'Traceback' not in err and len(err.splitlines()) == 1, err
    shown = ' '.join(args).replace(str(tmp_path), '<tmp>') if tmp_path else ' '.join(args)
    record_row(f'`{node} --ros-args {shown[:60]}`', 1, 'exit 2, one line, nothing runs',
               f'exit 2: "{err.replace(str(tmp_path), "<tmp>") if tmp_path else err}"'[:150])


def damaged_sample(tmp_path: Path, how: str = 'truncate', keep: float = 0.75,
                   metadata: bool = True) -> Path:
    """
    Copy the sample bag ``demo_qp`` and damage its MCAP file.

    ``truncate``: cut at ``keep`` of its size (as a killed recording leaves it);
    ``corrupt``: overwrite 6000 bytes at 3/4. Without ``metadata``, no metadata.yaml.
    """
    bag = tmp_path / 'damaged'
    shutil.copytree(BAGS / 'demo_qp', bag)
    if not metadata:
        (bag / 'metadata.yaml').unlink()
    mcap = next(bag.glob('*.mcap'))
    size = mcap.stat().st_size
    with open(mcap, 'r+b') as f:
        if how == 'truncate':
            f.truncate(int(size * keep))
        else:
            f.seek(int(size * 0.75))
            f.write(b'\x00\xff' * 3000)
    return bag
