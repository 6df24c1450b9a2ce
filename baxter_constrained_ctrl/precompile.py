"""
Compile the Numba kernels before they are needed, and say what that takes.

``python -m baxter_constrained_ctrl.precompile`` compiles every kernel, for the argument
types of a live run of each controller and each ``constrained_jacobian``, into the cache
of the copy of the package it imports (model/kernel_cache.py): setup.py runs it against
the installed copy, so that the first start of a node loads them (about 2 s) instead of
compiling them (about a minute on two cores). `preparing_kernels` wraps a node's start
and logs which of the two happens, and how long it took.
"""

from __future__ import annotations

import argparse
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
import sys
import time
from typing import Iterator, Protocol

from .errors import BaxterCtrlError
from .model import _kernels, kernel_cache

COMPILE_ESTIMATE = 'about a minute'
"""How long compiling every kernel takes: 38 s to 67 s measured on two shared cores."""
JACOBIANS = ('paper', 'nullspace')
"""The ``constrained_jacobian`` choices: each calls its own kernels."""


class Logger(Protocol):
    """What `preparing_kernels` logs with: an rclpy node's logger, or `logging`'s."""

    def info(self, message: str) -> object:
        """Log ``message`` as information."""

    def warning(self, message: str) -> object:
        """Log ``message`` as a warning."""


@dataclass(frozen=True)
class KernelCounts:
    """How many kernel signatures were loaded from the cache and compiled."""

    loaded: int
    compiled: int

    @staticmethod
    def now() -> KernelCounts:
        """Return the counts of this process so far."""
        return KernelCounts(
            sum(sum(k.stats.cache_hits.values()) for k in _kernels.KERNELS),
            sum(sum(k.stats.cache_misses.values()) for k in _kernels.KERNELS))

    def __sub__(self, other: KernelCounts) -> KernelCounts:
        return KernelCounts(self.loaded - other.loaded, self.compiled - other.compiled)


def outlook() -> tuple[str, bool]:
    """
    Return what preparing the kernels is about to do, and whether that is worth a warning.

    '' when they are in memory already (an earlier node or tool of this process).
    """
    kernels = _kernels.KERNELS
    if any(k.signatures for k in kernels):
        return '', False
    unavailable = kernel_cache.cache_unavailable()
    if unavailable is not None:
        return (f'preparing the compiled kernels: compiling them ({COMPILE_ESTIMATE}, at '
                f'every start: {unavailable}; set NUMBA_CACHE_DIR to a writable directory '
                'to keep them)'), True
    directory = kernel_cache.cache_directory(kernels)
    adopted = kernel_cache.adopted_from()
    source = f' (copied from the read-only install, {adopted})' if adopted else ''
    if not kernel_cache.missing(kernels):
        return f'preparing the compiled kernels: loading them from {directory}{source}', False
    return (f'preparing the compiled kernels: compiling them (first start after an install '
            f'that did not, {COMPILE_ESTIMATE}); they are kept in {directory}'), True


def summary(counts: KernelCounts, elapsed_s: float) -> str:
    """Return the line that says how the kernels were prepared in ``elapsed_s`` [s]."""
    where = kernel_cache.cache_directory(_kernels.KERNELS)
    kept = f', kept in {where}' if counts.compiled and where is not None else ''
    return (f'compiled kernels ready in {elapsed_s:.1f} s: {counts.loaded} loaded from the '
            f'cache, {counts.compiled} compiled{kept}')


@contextmanager
def preparing_kernels(logger: Logger) -> Iterator[None]:
    """
    Log what the warm-up inside the ``with`` block does to the kernels, and its time.

    Before: loading them from the cache, or compiling them (and why, where that is
    slow). After: the time and the counts. Nothing is logged when the kernels were in
    memory already, nor after an exception.
    """
    message, slow = outlook()
    if message:
        (logger.warning if slow else logger.info)(message)
    before, started = KernelCounts.now(), time.monotonic()
    yield
    if message:
        logger.info(summary(KernelCounts.now() - before, time.monotonic() - started))


def compile_all() -> KernelCounts:
    """Warm every kernel up: each controller (`warm_up`), each ``constrained_jacobian``."""
    from .factory import build_constrained_arm, warm_up
    from .params import load_config
    before = KernelCounts.now()
    for jacobian in JACOBIANS:
        config = load_config(overrides={'constrained_jacobian': jacobian})
        warm_up(config, build_constrained_arm(config))
    return KernelCounts.now() - before


def main(argv: list[str] | None = None) -> int:
    """Compile the kernels into the cache; exit status 1 when they cannot be kept."""
    parser = argparse.ArgumentParser(
        prog='python -m baxter_constrained_ctrl.precompile',
        description=__doc__.strip().split('\n\n')[0])
    parser.add_argument('--expect', type=Path, metavar='DIR',
                        help='refuse unless the package imported lies under DIR')
    args = parser.parse_args(argv)
    package = Path(__file__).resolve().parent
    if args.expect is not None and not package.is_relative_to(args.expect.resolve()):
        print(f'precompile: imported {package}, not the copy under {args.expect}',
              file=sys.stderr)
        return 1
    unavailable = kernel_cache.cache_unavailable()
    if unavailable is not None:
        print(f'precompile: nowhere to keep the compiled kernels: {unavailable}',
              file=sys.stderr)
        return 1
    started = time.monotonic()
    try:
        counts = compile_all()
    except BaxterCtrlError as exc:
        print(f'precompile: {exc}', file=sys.stderr)
        return 1
    where = kernel_cache.cache_directory(_kernels.KERNELS)
    print(f'precompile: {summary(counts, time.monotonic() - started)}'
          + ('' if counts.compiled else f' (cache: {where})'))
    return 0


if __name__ == '__main__':
    sys.exit(main())
