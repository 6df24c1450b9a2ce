r"""
A study's analysis: per plant and fixed setting, the non-dominated (W_M, W_C) settings.

Rows are grouped by what the design holds fixed (``config``, ``plant`` and the plant's
timing); within a group, the runs of one setting of the varied parameters (one per seed)
are taken together: W_M and W_C their means, the error their worst. A setting *holds the
error bound* when every run of it finished and its settled error
``max_abs_error_after_settle_mm`` (the first second left out) is within its
``error_bound_mm`` (the spec's, or 1.05 delta of the run). Among those, a setting is on
the front when no other dominates it in (W_M, W_C), both maximised (`pareto.non_dominated`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Mapping

import numpy as np

from .design import TIMING_COLUMNS
from .store import is_nan

GROUP_COLUMNS = ('config', 'plant') + TIMING_COLUMNS
ERROR_COLUMN = 'max_abs_error_after_settle_mm'


@dataclass(frozen=True)
class Setting:
    """One setting of the varied parameters in one group, over its seeds."""

    values: Mapping[str, Any]
    runs: int
    failed: int
    W_M: float
    W_C: float
    max_error_mm: float
    error_bound_mm: float
    fallbacks: int

    @property
    def holds(self) -> bool:
        """Return True if every run finished within the error bound."""
        return self.failed == 0 and self.runs > 0 and self.max_error_mm <= self.error_bound_mm


@dataclass(frozen=True)
class Group:
    """The settings run with one fixed setting (config, plant, timing), and their front."""

    fixed: Mapping[str, Any]
    settings: tuple[Setting, ...]
    front: tuple[Setting, ...]
    """The non-dominated settings that hold the bound, by decreasing W_M."""

    def title(self, shown: Iterable[str] | None = None) -> str:
        """
        Return e.g. ``dynamic, controller.yaml, publish_rate_hz 100``.

        ``shown``: the fixed columns to name (default all; the plant is always named).
        """
        shown = list(self.fixed) if shown is None else list(shown)
        parts = [str(self.fixed['plant'])]
        parts += [f'{k} {_fmt(v)}' if k != 'config' else str(v)
                  for k, v in self.fixed.items()
                  if k != 'plant' and k in shown and v is not None]
        return ', '.join(parts)


def design_parameters_of(spec: Mapping[str, Any]) -> list[str]:
    """Return the varied parameters of a spec as run (``spec.yaml``): grid, then sample."""
    grids = spec.get('grid') or []
    names: dict[str, None] = {}
    for grid in grids if isinstance(grids, list) else [grids]:
        names.update(dict.fromkeys(grid))
    names.update(dict.fromkeys((spec.get('sample') or {}).get('ranges', {})))
    return list(names)


def analyse(rows: Iterable[Mapping[str, Any]], varied: list[str],
            error_bound_mm: float | None = None) -> list[Group]:
    """Group ``rows`` and find each group's front; ``error_bound_mm`` overrides the rows'."""
    from ..pareto import non_dominated
    groups: dict[tuple, dict[tuple, list[Mapping[str, Any]]]] = {}
    for row in rows:
        fixed = tuple(row.get(c) for c in GROUP_COLUMNS)
        setting = tuple(_key(row.get(c)) for c in varied)
        groups.setdefault(fixed, {}).setdefault(setting, []).append(row)
    out = []
    for fixed, by_setting in groups.items():
        settings = tuple(_setting(runs, varied, error_bound_mm) for runs in by_setting.values())
        holding = [s for s in settings if s.holds]
        front: list[Setting] = []
        if holding:
            keep = non_dominated(np.array([[s.W_M, s.W_C] for s in holding]))
            front = sorted((s for s, k in zip(holding, keep) if k), key=lambda s: -s.W_M)
        out.append(Group(dict(zip(GROUP_COLUMNS, fixed)), settings, tuple(front)))
    return out


def _key(value: Any) -> Any:
    return tuple(value) if isinstance(value, list) else value


def _setting(runs: list[Mapping[str, Any]], varied: list[str],
             error_bound_mm: float | None) -> Setting:
    ok = [r for r in runs if is_nan(r.get('error')) and not is_nan(r.get('W_M'))]
    bound = error_bound_mm if error_bound_mm is not None else min(
        float(r['error_bound_mm']) for r in runs)
    return Setting(
        values={c: runs[0].get(c) for c in varied}, runs=len(runs),
        failed=len(runs) - len(ok),
        W_M=float(np.mean([r['W_M'] for r in ok])) if ok else float('nan'),
        W_C=float(np.mean([r['W_C'] for r in ok])) if ok else float('nan'),
        max_error_mm=max((float(r[ERROR_COLUMN]) for r in ok), default=float('nan')),
        error_bound_mm=bound, fallbacks=sum(int(r.get('fallbacks') or 0) for r in ok))


def _fmt(value: Any) -> str:
    if isinstance(value, float):
        return f'{value:.6g}'
    if isinstance(value, (list, tuple)):
        return '[' + ', '.join(_fmt(v) for v in value) + ']'
    return str(value)


def differing(values: Iterable[Mapping[str, Any]]) -> list[str]:
    """Return the keys with at least two different values (None aside) across ``values``."""
    values = list(values)
    keys = list(dict.fromkeys(k for v in values for k in v))
    return [k for k in keys
            if len({repr(v.get(k)) for v in values if v.get(k) is not None}) > 1]


def format_report(groups: list[Group], varied: list[str]) -> str:
    """
    Return, per group, a line of counts and a Markdown table of the front (best first).

    A group is named by its plant and the fixed settings that differ between groups.
    """
    blocks = []
    shown = differing(g.fixed for g in groups)
    for group in groups:
        held = sum(s.holds for s in group.settings)
        failed = sum(s.failed for s in group.settings)
        head = (f'{group.title(shown)}: {len(group.settings)} settings, {held} hold the error '
                f'bound, {len(group.front)} non-dominated' + (f', {failed} runs failed'
                                                              if failed else ''))
        names = varied + ['W_M', 'W_C', 'max e after 1 s [mm]', 'bound [mm]', 'runs',
                          'fallbacks']
        lines = [head, '', '| ' + ' | '.join(names) + ' |', '|' + '---|' * len(names)]
        for s in group.front:
            cells = [_fmt(s.values[c]) for c in varied]
            cells += [f'{s.W_M:.4f}', f'{s.W_C:.2f}', f'{s.max_error_mm:.3f}',
                      f'{s.error_bound_mm:.3f}', str(s.runs), str(s.fallbacks)]
            lines.append('| ' + ' | '.join(cells) + ' |')
        if not group.front:
            lines = [head + ' (no setting holds the bound)']
        blocks.append('\n'.join(lines))
    return '\n\n'.join(blocks)


def plot_groups(groups: list[Group], varied: list[str], directory: str | Path) -> list[Path]:
    """Draw each group's settings and front as ``front-<n>.png`` in ``directory``."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    paths = []
    for n, group in enumerate(groups, 1):
        labelled = differing(s.values for s in group.settings) or varied
        fig, ax = plt.subplots(figsize=(7, 5))
        ok = [s for s in group.settings if not s.holds and not np.isnan(s.W_M)]
        dom = [s for s in group.settings if s.holds and s not in group.front]
        ax.scatter([s.W_M for s in ok], [s.W_C for s in ok], marker='.', color='0.8',
                   label=f'outside the error bound ({len(ok)})')
        ax.scatter([s.W_M for s in dom], [s.W_C for s in dom], marker='x', color='0.5',
                   label=f'dominated ({len(dom)})')
        front = sorted(group.front, key=lambda s: s.W_M)
        ax.plot([s.W_M for s in front], [s.W_C for s in front], 'o-', color='tab:red',
                label=f'non-dominated ({len(front)})')
        # label the front where labels do not pile up: at least 6 % of the axes apart
        drawn = [s for s in group.settings if not np.isnan(s.W_M)]
        span = np.ptp([[s.W_M, s.W_C] for s in drawn], axis=0) + 1e-12 if drawn else 1.0
        last = None
        for s in front:
            here = np.array([s.W_M, s.W_C]) / span
            if last is None or np.linalg.norm(here - last) > 0.06:
                ax.annotate(', '.join(f'{k}={_fmt(s.values[k])}' for k in labelled),
                            (s.W_M, s.W_C), textcoords='offset points', xytext=(4, 4),
                            fontsize=6)
                last = here
        ax.set_xlabel('W_M = Σ w_M T')
        ax.set_ylabel('W_C = Σ w_C T')
        bounds = sorted({s.error_bound_mm for s in group.settings})
        bound = f'{bounds[0]:g} mm' if len(bounds) == 1 else "each run's"
        ax.set_title(f'{group.title()}\nerror bound (settled max |e|): {bound}', fontsize=8)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        path = Path(directory) / f'front-{n}.png'
        fig.savefig(path, dpi=110)
        plt.close(fig)
        paths.append(path)
    return paths
