"""Where the compiled kernels are kept, and what a node says while it prepares them."""

import importlib.util
import itertools
from types import SimpleNamespace

from baxter_constrained_ctrl import precompile
from baxter_constrained_ctrl.model import _kernels, kernel_cache
import numba
from numba.core import caching
import pytest

KERNEL_MODULE = """
from baxter_constrained_ctrl.model import kernel_cache

KERNELS = []


@kernel_cache.njit_cached
def twice(x):
    return 2.0 * x


KERNELS.append(twice)
kernel_cache.adopt_installed_cache(KERNELS)
"""
"""A one-kernel stand-in for `_kernels`: compiles in a fraction of a second."""
_names = itertools.count()


class Logger:
    """Collects (level, message) as a node's logger would print them."""

    def __init__(self):
        self.lines = []

    def info(self, message):
        self.lines.append(('info', message))

    def warning(self, message):
        self.lines.append(('warning', message))


def fresh_import(directory):
    """Import the stand-in in ``directory`` as a new module: new, uncompiled dispatchers."""
    path = directory / 'tiny_kernels.py'
    if not path.exists():
        path.write_text(KERNEL_MODULE)
    spec = importlib.util.spec_from_file_location(f'tiny_kernels_{next(_names)}', path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def prepare(monkeypatch, module):
    """Run the stand-in's kernel inside `preparing_kernels`; return what was logged."""
    monkeypatch.setattr(precompile, '_kernels', module)
    logger = Logger()
    with precompile.preparing_kernels(logger):
        assert module.twice(1.5) == 3.0
    return logger.lines


def test_compiled_once_then_loaded_then_in_memory(tmp_path, monkeypatch):
    module = fresh_import(tmp_path)
    cache = tmp_path / '__pycache__'
    (level, before), (_, after) = prepare(monkeypatch, module)
    assert level == 'warning' and 'compiling them' in before and str(cache) in before
    assert '0 loaded from the cache, 1 compiled' in after
    (level, before), (_, after) = prepare(monkeypatch, fresh_import(tmp_path))
    assert level == 'info' and before.endswith(f'loading them from {cache}')
    assert '1 loaded from the cache, 0 compiled' in after
    assert prepare(monkeypatch, module) == []          # nothing to prepare: nothing said


def test_an_install_cache_numba_skips_is_copied_to_the_one_it_uses(tmp_path, monkeypatch):
    install = tmp_path / 'install'
    install.mkdir()
    prepare(monkeypatch, fresh_import(install))       # the install's own __pycache__
    user = tmp_path / 'user'
    monkeypatch.setattr(numba.config, 'CACHE_DIR', str(user))   # what Numba uses first
    monkeypatch.setitem(kernel_cache._state, 'adopted', None)
    module = fresh_import(install)
    assert kernel_cache.cache_directory(module.KERNELS).parent == user
    assert kernel_cache.adopted_from() == install / '__pycache__'
    (_, before), (_, after) = prepare(monkeypatch, module)
    assert '(copied from the read-only install' in before
    assert '1 loaded from the cache, 0 compiled' in after
    # copied once: an index Numba writes there later is not overwritten
    assert kernel_cache.adopt_installed_cache(module.KERNELS) == 0


def test_nowhere_writable_compiles_without_a_cache_and_says_so(tmp_path, monkeypatch):
    monkeypatch.setattr(caching.CacheImpl, '_locator_classes', [])   # "no locator"
    monkeypatch.setitem(kernel_cache._state, 'unavailable', None)
    module = fresh_import(tmp_path)
    assert kernel_cache.cache_directory(module.KERNELS) is None
    assert 'not writable' in kernel_cache.cache_unavailable()
    (level, before), (_, after) = prepare(monkeypatch, module)
    assert level == 'warning' and 'at every start' in before and 'NUMBA_CACHE_DIR' in before
    assert '1 compiled' in after


def test_the_package_kernels_are_all_cached_kernels():
    assert len(_kernels.KERNELS) >= 10
    assert all(isinstance(k, numba.core.registry.CPUDispatcher) for k in _kernels.KERNELS)
    index = kernel_cache.index_file(_kernels.row_svd)
    assert index.startswith('_kernels.row_svd-') and index.endswith('.nbi')


def test_precompile_refuses_another_copy_than_the_one_expected(tmp_path, capsys):
    assert precompile.main(['--expect', str(tmp_path)]) == 1
    assert 'not the copy under' in capsys.readouterr().err


@pytest.mark.parametrize('counts, text', [
    (precompile.KernelCounts(7, 0), '7 loaded from the cache, 0 compiled'),
    (precompile.KernelCounts(0, 14), '0 loaded from the cache, 14 compiled, kept in'),
])
def test_summary(counts, text, monkeypatch):
    monkeypatch.setattr(precompile, '_kernels', SimpleNamespace(KERNELS=_kernels.KERNELS))
    assert text in precompile.summary(counts, 1.25)
    assert precompile.summary(counts, 1.25).startswith('compiled kernels ready in 1.2 s')
