"""Shared helpers of the tests: the paper pose, random poses, central differences, waits."""

from __future__ import annotations

import time
from typing import Callable

from baxter_constrained_ctrl.params import load_config, PAPER_THETA0
import numpy as np

THETA0 = np.array(PAPER_THETA0)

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


def wait_until(predicate: Callable[[], object], timeout: float, what: str = 'the condition',
               step: Callable[[], None] | None = None, poll_s: float = 0.05) -> float:
    """
    Call ``step()`` (default: sleep ``poll_s`` [s]) until ``predicate()`` is true.

    Returns the monotonic time [s] at which it was; fails the test, naming ``what``, once
    ``timeout`` [s] have passed without it. The tests wait on what they need this way,
    never for a fixed time.
    """
    end = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > end:
            raise AssertionError(f'waited {timeout:g} s for {what}, in vain')
        if step is None:
            time.sleep(poll_s)
        else:
            step()
    return time.monotonic()
