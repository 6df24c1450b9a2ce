"""
Where the compiled kernels (`_kernels`) are kept between runs.

Numba keeps a function compiled with ``cache=True`` in the first writable one of
``NUMBA_CACHE_DIR`` (when set), ``__pycache__`` beside its source, and the user's cache
(``~/.cache/numba``). An entry is found again by the source (its content since Numba 0.68,
its mtime and size before), the argument types, the CPU and Numba's version, not by the
path. An install compiles the kernels into its own ``__pycache__`` (setup.py). Numba does
not read a ``__pycache__`` it cannot write, so where the install is read-only
`adopt_installed_cache` copies its entries to where Numba looks instead; where nothing is
writable the kernels are compiled without a cache, at every start (`cache_unavailable`).
"""

from __future__ import annotations

import glob
import inspect
from pathlib import Path
import shutil
import sys
from typing import Callable

import numba

_state: dict[str, object] = {'unavailable': None, 'adopted': None}


def njit_cached(function: Callable, **options):
    """Return ``numba.njit(cache=True, **options)(function)``, uncached if nowhere is writable."""
    if _state['unavailable'] is None:
        try:
            return numba.njit(cache=True, **options)(function)
        except RuntimeError as exc:          # Numba: "cannot cache function ...: no locator"
            if 'cannot cache' not in str(exc):
                raise
            _state['unavailable'] = (f'{install_cache_directory(function)} and the user cache '
                                     '(~/.cache/numba, NUMBA_CACHE_DIR) are not writable')
    return numba.njit(**options)(function)


def cache_unavailable() -> str | None:
    """Return why the kernels are compiled without a cache (at every start), or None."""
    return _state['unavailable']


def adopted_from() -> Path | None:
    """Return the read-only install cache `adopt_installed_cache` copied from, or None."""
    return _state['adopted']


def install_cache_directory(function: Callable) -> Path:
    """Return the ``__pycache__`` beside the source of ``function`` (or of its kernel)."""
    function = getattr(function, 'py_func', function)
    return Path(inspect.getfile(function)).parent / '__pycache__'


def cache_directory(kernels: list) -> Path | None:
    """Return the directory Numba keeps ``kernels`` in (one source file: one), or None."""
    path = kernels[0].stats.cache_path if kernels else None
    return Path(path) if path is not None else None


def index_file(kernel) -> str:
    """Return the name of Numba's index of ``kernel``: ``<module>.<name>-<line>.pyXY.nbi``."""
    function = kernel.py_func
    module = Path(inspect.getfile(function)).stem
    version = f'{sys.version_info[0]}{sys.version_info[1]}{getattr(sys, "abiflags", "")}'
    return f'{module}.{function.__qualname__}-{function.__code__.co_firstlineno}.py{version}.nbi'


def cached_alone(kernels: list) -> list:
    """Return those of ``kernels`` Numba caches on their own (not those always inlined)."""
    return [k for k in kernels if k.targetoptions.get('inline') != 'always']


def missing(kernels: list) -> int:
    """Return how many of ``kernels`` have no index in their cache (they will be compiled)."""
    directory = cache_directory(kernels)
    kernels = cached_alone(kernels)
    if directory is None:
        return len(kernels)
    return sum(not (directory / index_file(kernel)).is_file() for kernel in kernels)


def adopt_installed_cache(kernels: list) -> int:
    """
    Copy the install's cache entries of ``kernels`` to where Numba keeps them instead.

    Only when that is not the install's own ``__pycache__`` (read-only, or
    ``NUMBA_CACHE_DIR`` set), and only entries newer than the copy there: an index Numba
    has written since (another argument type compiled) is kept. Numba checks each entry as
    it loads it; one that does not fit (other source, CPU or Numba) is compiled again.
    Returns how many indexes were copied.
    """
    target = cache_directory(kernels)
    if target is None:
        return 0
    source = install_cache_directory(kernels[0])
    if target == source or not source.is_dir():
        return 0
    copied = 0
    for kernel in cached_alone(kernels):
        index = source / index_file(kernel)
        destination = target / index.name
        try:
            if not index.is_file() or (destination.is_file() and
                                       destination.stat().st_mtime >= index.stat().st_mtime):
                continue
            # the old index first: never one naming data files that were replaced
            destination.unlink(missing_ok=True)
            for data in source.glob(glob.escape(index.name[:-len('.nbi')]) + '.*.nbc'):
                shutil.copy2(data, target / data.name)
            shutil.copy2(index, destination)
        except OSError:                      # left to Numba: compiled, as without a copy
            continue
        copied += 1
    if copied:
        _state['adopted'] = source
    return copied
