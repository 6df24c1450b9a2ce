"""
A design study's specification: what to vary, on which plants, with which seeds.

A spec is a YAML mapping (doc/studies.md)::

    config: config/controller.yaml     # base parameter file(s): a path or a name in config/
    duration: 20.0                     # any schema parameter: fixed for every run
    plants: [synchronous, dynamic]     # synchronous | kinematic | dynamic
    plant: {publish_rate: [100, 500], latency: [0.002], jitter: [0.0]}
    grid: {controller: [qp], alpha: [0.0, 0.5, 1.0]}    # full factorial (or a list of them)
    sample: {n: 64, method: sobol, ranges: {alpha: [0, 1], kp: [1, 50]}}
    seeds: [0, 1]
    error_bound_mm: 1.5                # the analysis' bound (default 1.05 delta of each run)

`load_spec` checks every key and every value against the parameter schema and returns a
frozen `StudySpec`; `StudySpec.as_dict` is the normalised form written to ``spec.yaml``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping


from ..closed_loop import PlantTiming
from ...errors import InvalidParameter
from ...interface import SIMULATION_PLANTS, SYNCHRONOUS
from ...params import CONTROLLER_PARAMETERS, validate
from ...params.schema import load_yaml, read_text
from ...resources import config_path, share_directory

PLANT_NAMES = SIMULATION_PLANTS
"""``synchronous``: `simulate` (theta += theta_dot T); the others: `simulate_plant`."""
TIMING_KEYS = {'publish_rate': 'publish_rate_hz', 'latency': 'latency_s',
               'jitter': 'jitter_s', 'command_latency': 'command_latency_s',
               'command_jitter': 'command_jitter_s',
               'step': 'step_s'}
"""The spec's ``plant:`` keys and the `PlantTiming` field each sets."""
SAMPLE_METHODS = ('sobol', 'lhs', 'random')
STUDY_KEYS = ('config', 'plants', 'plant', 'grid', 'sample', 'seeds', 'error_bound_mm')
SCHEMA = {spec.name: spec for spec in CONTROLLER_PARAMETERS}
"""The controller's parameters by name: what a spec may fix, vary or sample."""
MAX_RUNS = 10_000
"""Default of ``--max-runs``: a larger design is refused before anything runs."""


class InvalidSpec(InvalidParameter):
    """A study spec names an unknown key, an out-of-range value or an empty design."""


@dataclass(frozen=True)
class Sample:
    """A space-filling design: ``n`` points over ``ranges`` (closed intervals)."""

    n: int
    method: str
    ranges: Mapping[str, tuple[float, float]]
    seed: int = 0


@dataclass(frozen=True)
class StudySpec:
    """A validated study: base files, fixed values, plants, the design, seeds."""

    configs: tuple[str | None, ...] = (None,)
    overrides: Mapping[str, Any] = field(default_factory=dict)
    plants: tuple[str, ...] = (SYNCHRONOUS,)
    timing: Mapping[str, tuple[float, ...]] = field(default_factory=dict)
    grids: tuple[Mapping[str, tuple], ...] = ()
    sample: Sample | None = None
    seeds: tuple[int, ...] = (0,)
    error_bound_mm: float | None = None

    @property
    def design_parameters(self) -> tuple[str, ...]:
        """Return the names the grid(s) and the sample vary, in spec order."""
        names: dict[str, None] = {}
        for grid in self.grids:
            names.update(dict.fromkeys(grid))
        if self.sample is not None:
            names.update(dict.fromkeys(self.sample.ranges))
        return tuple(names)

    def as_dict(self) -> dict[str, Any]:
        """Return the normalised spec (YAML-ready; `load_spec` reads it back equal)."""
        out: dict[str, Any] = {}
        out['config'] = self.configs[0] if len(self.configs) == 1 else list(self.configs)
        out.update({k: _plain(v) for k, v in self.overrides.items()})
        out['plants'] = list(self.plants)
        if self.timing:
            out['plant'] = {k: list(v) for k, v in self.timing.items()}
        if self.grids:
            grids = [{k: _plain(v) for k, v in g.items()} for g in self.grids]
            out['grid'] = grids[0] if len(grids) == 1 else grids
        if self.sample is not None:
            out['sample'] = {'n': self.sample.n, 'method': self.sample.method,
                             'ranges': {k: list(v) for k, v in self.sample.ranges.items()},
                             'seed': self.sample.seed}
        out['seeds'] = list(self.seeds)
        if self.error_bound_mm is not None:
            out['error_bound_mm'] = self.error_bound_mm
        return out


def _plain(value: Any) -> Any:
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value


def read_spec_file(path: str | Path) -> StudySpec:
    """Read and check a spec file; ``config`` paths are taken relative to the file first."""
    path = Path(path)
    try:                               # the package's file rules (params.schema)
        document = load_yaml(read_text(path, 'study spec'), str(path))
    except InvalidParameter as exc:
        raise InvalidSpec(str(exc)) from None
    try:
        return load_spec(document, base_dir=path.parent)
    except InvalidSpec as exc:
        raise InvalidSpec(f'{path}: {exc}') from None


def load_spec(document: Any, base_dir: str | Path | None = None) -> StudySpec:
    """Return the `StudySpec` of a spec mapping; raise `InvalidSpec` with the reason."""
    if not isinstance(document, dict) or not document:
        raise InvalidSpec('a study spec is a mapping with at least a grid, a sample or '
                          f'plants; got {document!r}')
    unknown = [k for k in document if k not in STUDY_KEYS and k not in SCHEMA]
    if unknown:
        raise InvalidSpec(f'unknown key {unknown[0]!r}: neither a study key '
                          f'({", ".join(STUDY_KEYS)}) nor a parameter; known parameters: '
                          f'{", ".join(sorted(SCHEMA))}')
    configs = _configs(document.get('config'), base_dir)
    overrides = {k: _checked(k, v, k) for k, v in document.items() if k in SCHEMA}
    plants = _names('plants', document.get('plants', [SYNCHRONOUS]), PLANT_NAMES)
    seeds = tuple(_seed(s) for s in _list('seeds', document.get('seeds', [0])))
    _unique('seeds', seeds)
    spec = StudySpec(
        configs=configs, overrides=overrides, plants=plants,
        timing=_timing(document.get('plant', {})), grids=_grids(document.get('grid')),
        sample=_sample(document['sample']) if 'sample' in document else None, seeds=seeds,
        error_bound_mm=_bound(document.get('error_bound_mm')))
    fixed = set(spec.overrides) & set(spec.design_parameters)
    if fixed:
        name = sorted(fixed)[0]
        raise InvalidSpec(f'{name} is both fixed (top level) and varied (grid or sample); '
                          'give it in one place')
    return spec


def _list(key: str, value: Any) -> list:
    if not isinstance(value, list):
        raise InvalidSpec(f'{key} must be a list, got {value!r}')
    if not value:
        raise InvalidSpec(f'{key} is empty: the study would run nothing')
    return value


def _unique(key: str, values) -> None:
    seen = []
    for value in values:
        if value in seen:
            raise InvalidSpec(f'{key} lists {value!r} twice')
        seen.append(value)


def _checked(name: str, value: Any, where: str) -> Any:
    try:
        return validate(name, value, SCHEMA)
    except InvalidParameter as exc:
        raise InvalidSpec(f'{where}: {exc}') from None


def _names(key: str, value: Any, allowed: tuple[str, ...]) -> tuple[str, ...]:
    names = _list(key, value)
    for name in names:
        if name not in allowed:
            raise InvalidSpec(f'{key}: {name!r} is not one of {", ".join(allowed)}')
    _unique(key, names)
    return tuple(names)


def _seed(value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise InvalidSpec(f'seeds must be whole numbers >= 0, got {value!r}')
    return value


def _bound(value: Any) -> float | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0:
        raise InvalidSpec(f'error_bound_mm must be a number > 0 [mm], got {value!r}')
    return float(value)


def resolve_config(name: str, base_dir: str | Path | None = None) -> Path:
    """
    Return the file of ``config``: a path or a name in the package's ``config/``.

    A relative path is looked up beside the spec (``base_dir``), then in the current
    directory; ``NAME`` and ``config/NAME`` also find the package's own files.
    """
    candidates = [Path(name)] if Path(name).is_absolute() else (
        [Path(base_dir) / name] if base_dir is not None else []) + [Path(name)]
    for path in candidates:
        if path.is_file():
            return path.resolve()
    shipped = config_path(Path(name).name)
    if shipped.is_file() and Path(name).parent in (Path('.'), Path('config')):
        return shipped
    raise InvalidSpec(f'config {name!r}: no such file (looked in '
                      f'{", ".join(str(p) for p in candidates)} and the package\'s config/)')


def _configs(value: Any, base_dir: str | Path | None) -> tuple[str | None, ...]:
    if value is None:
        return (None,)
    names = value if isinstance(value, list) else [value]
    if not names:
        raise InvalidSpec('config is empty: give a parameter file, a list of them, or '
                          'leave it out for the built-in defaults')
    out = []
    for name in names:
        if not isinstance(name, str):
            raise InvalidSpec(f'config must be a file name or a list of them, got {name!r}')
        path = resolve_config(name, base_dir)
        shipped = share_directory() / 'config'
        # a shipped file keeps its name: the spec as run then works on any install
        out.append(path.name if path.parent == shipped.resolve() or path.parent == shipped
                   else str(path))
    _unique('config', out)
    return tuple(out)


def _timing(value: Any) -> dict[str, tuple[float, ...]]:
    if not isinstance(value, dict):
        raise InvalidSpec(f'plant must map timing names ({", ".join(TIMING_KEYS)}) to '
                          f'lists of values, got {value!r}')
    timing = {}
    for key, levels in value.items():
        if key not in TIMING_KEYS:
            raise InvalidSpec(f'plant: unknown timing {key!r}; known: '
                              f'{", ".join(TIMING_KEYS)}')
        checked = []
        for level in _list(f'plant {key}', levels):
            if isinstance(level, bool) or not isinstance(level, (int, float)):
                raise InvalidSpec(f'plant {key} must be numbers, got {level!r}')
            try:
                PlantTiming(**{TIMING_KEYS[key]: float(level)})
            except InvalidParameter as exc:
                raise InvalidSpec(f'plant {key}: {exc}') from None
            checked.append(float(level))
        _unique(f'plant {key}', checked)
        timing[key] = tuple(checked)
    return timing


def _grids(value: Any) -> tuple[dict[str, tuple], ...]:
    if value is None:
        return ()
    grids = value if isinstance(value, list) else [value]
    if not grids:
        raise InvalidSpec('grid is empty: the study would run nothing')
    out = []
    for grid in grids:
        if not isinstance(grid, dict) or not grid:
            raise InvalidSpec('grid must map parameter names to lists of values (or be a '
                              f'list of such mappings), got {grid!r}')
        checked = {}
        for name, levels in grid.items():
            if name not in SCHEMA:
                _checked(name, None, 'grid')       # the schema's message: unknown name
            values = [_checked(name, v, f'grid {name}') for v in _list(f'grid {name}', levels)]
            _unique(f'grid {name}', values)
            checked[name] = tuple(tuple(v) if isinstance(v, list) else v for v in values)
        out.append(checked)
    return tuple(out)


def _sample(value: Any) -> Sample:
    if not isinstance(value, dict):
        raise InvalidSpec(f'sample must be a mapping {{n, method, ranges}}, got {value!r}')
    unknown = set(value) - {'n', 'method', 'ranges', 'seed'}
    if unknown:
        raise InvalidSpec(f'sample: unknown key {sorted(unknown)[0]!r}; known: n, method, '
                          'ranges, seed')
    n = value.get('n')
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise InvalidSpec(f'sample n must be a whole number >= 1, got {n!r}')
    method = value.get('method', 'sobol')
    if method not in SAMPLE_METHODS:
        raise InvalidSpec(f'sample method must be one of {", ".join(SAMPLE_METHODS)}, '
                          f'got {method!r}')
    ranges = value.get('ranges')
    if not isinstance(ranges, dict) or not ranges:
        raise InvalidSpec(f'sample ranges must map parameters to [low, high], got {ranges!r}')
    checked = {}
    for name, bounds in ranges.items():
        spec = SCHEMA.get(name)
        if spec is None:
            _checked(name, None, 'sample')
        if isinstance(spec.default, (bool, str, list)):
            raise InvalidSpec(f'sample ranges: {name} is not a number; vary it in the grid')
        if not (isinstance(bounds, list) and len(bounds) == 2):
            raise InvalidSpec(f'sample ranges {name} must be [low, high], got {bounds!r}')
        lo, hi = (_checked(name, b, f'sample ranges {name}') for b in bounds)
        if not lo < hi:
            raise InvalidSpec(f'sample ranges {name}: low must be < high, got {bounds!r}')
        checked[name] = (lo, hi)
    seed = _seed(value.get('seed', 0))
    return Sample(n=n, method=method, ranges=checked, seed=seed)
