"""The definition of a sweep: its cells (a grid of ``axes`` and/or a list of ``points`` over a
base :class:`~dualarc.studies.feasibility.CaseConfig`), their keys, the blocks of runs, and the
per-run seeds (see :mod:`dualarc.scale.sweep` for the whole picture).

Every cell's configuration is built and validated when the :class:`Sweep` is created,
including the ranges of :data:`dualarc.validation.CONFIG_RANGES` (``duration`` at most an
hour, ...), so that a bad value fails at once, naming the cell, before anything runs.
"""

from __future__ import annotations

import hashlib
import itertools
import json
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, field, fields, replace
from typing import Any

import numpy as np

from ..studies.feasibility import CaseConfig
from ..validation import check_config

__all__ = ["SWEEPABLE", "Block", "Cell", "Sweep", "cell_key", "run_seed"]

_FIELD_DEFAULTS = {f.name: f.default for f in fields(CaseConfig)}
#: CaseConfig fields a sweep may vary (``runs`` and ``seed`` belong to the sweep itself;
#: ``keep_data`` is the ``histories`` option; ``seed_stream`` is the as-published
#: confirmation's: a sweep's runs have seeds of their own, :func:`run_seed`).
SWEEPABLE: tuple[str, ...] = tuple(n for n in _FIELD_DEFAULTS
                                   if n not in ("runs", "seed", "keep_data", "seed_stream"))

#: Columns of the tidy table (one row per run and metric) and their types.
def _normalise(name: str, value: Any) -> Any:
    """A parameter value in the canonical Python type of its CaseConfig field."""
    if name not in _FIELD_DEFAULTS:
        raise ValueError(
            f"unknown sweep parameter {name!r}; sweepable CaseConfig fields: "
            f"{', '.join(SWEEPABLE)}"
        )
    if name not in SWEEPABLE:
        raise ValueError(
            f"parameter {name!r} cannot be swept: 'runs' and 'seed' are the sweep's own "
            "(Sweep.runs, Sweep.seed; each run has its own seed, so 'seed_stream' is fixed) "
            "and 'keep_data' is the 'histories' option"
        )
    kind = type(_FIELD_DEFAULTS[name])
    if kind is tuple:
        if isinstance(value, str) or not isinstance(value, Sequence):
            raise ValueError(f"parameter {name!r} takes a list of names; got {value!r}")
        return tuple(str(v) for v in value)
    if kind is bool and isinstance(value, np.bool_):
        return bool(value)
    if kind is int and isinstance(value, np.integer):
        return int(value)
    if kind is float and isinstance(value, (int, float, np.integer, np.floating)) \
            and not isinstance(value, (bool, np.bool_)):
        return float(value)
    return value


def _canonical(obj: Any) -> str:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False)


def _config_dict(cfg: CaseConfig) -> dict[str, Any]:
    d = asdict(cfg)
    if not d["seed_stream"]:  # the study's own stream: keys and fingerprints as before it
        del d["seed_stream"]
    for k in ("estimators", "peers"):
        d[k] = list(d[k])
    return d


def _config_from_dict(d: Mapping[str, Any]) -> CaseConfig:
    kw = {k: _normalise(k, v) if k in SWEEPABLE else v for k, v in d.items()}
    return CaseConfig(**kw)


def cell_key(cfg: CaseConfig) -> str:
    """Stable 16-hex-digit key of a cell: a hash of its configuration (runs, seed and
    keep_data excluded)."""
    d = _config_dict(replace(cfg, runs=1, seed=0, keep_data=False))
    return hashlib.sha256(_canonical(d).encode()).hexdigest()[:16]


def run_seed(sweep_seed: int, key: str, run: int) -> int:
    """The seed of run ``run`` of the cell with key ``key``: 63 bits from
    ``SeedSequence(entropy=sweep_seed, spawn_key=(key as two 32-bit words, run))``."""
    words = tuple(int(key[i : i + 8], 16) for i in range(0, len(key), 8))
    ss = np.random.SeedSequence(entropy=int(sweep_seed), spawn_key=(*words, int(run)))
    return int(ss.generate_state(1, np.uint64)[0]) >> 1


@dataclass(frozen=True)
class Cell:
    """One configuration of a sweep: its position, key, the swept values and the full config
    (``runs=1``, ``seed=0``: each run gets its own seed)."""

    index: int
    key: str
    params: dict[str, Any]
    config: CaseConfig

    def describe(self) -> str:
        if not self.params:
            return "base configuration"
        parts = []
        for k, v in self.params.items():
            if isinstance(v, tuple):
                v = "+".join(v)
            elif isinstance(v, float):
                v = f"{v:.6g}"
            parts.append(f"{k}={v}")
        return " ".join(parts)


@dataclass(frozen=True)
class Block:
    """Runs ``start .. stop-1`` of one cell: the unit of work and of storage."""

    cell: Cell
    start: int
    stop: int

    @property
    def id(self) -> str:
        return f"{self.cell.key}-{self.start:06d}-{self.stop:06d}"


@dataclass(frozen=True)
class Sweep:
    """A sweep: base configuration x (grid of ``axes`` and/or list of ``points``) x runs.

    Attributes
    ----------
    name:
        Recorded in every row (``sweep`` column).
    base:
        The :class:`CaseConfig` every cell starts from (its ``runs``, ``seed`` and
        ``keep_data`` are ignored).
    axes:
        ``{parameter: [values]}``: every combination (full grid, first axis slowest).
        Parameters are :data:`SWEEPABLE` ``CaseConfig`` field names, values in SI.
    points:
        ``[{parameter: value, ...}, ...]``: explicit cells (a point may set several
        parameters; unset ones keep the base value).  With ``axes`` too, every point is
        combined with every grid cell.  Neither: one cell, the base (plain Monte Carlo).
    runs:
        Seeded runs per cell.
    seed:
        Sweep seed (non-negative integer).
    description:
        Free text (not part of the fingerprint).
    """

    name: str
    base: CaseConfig = field(default_factory=CaseConfig)
    axes: Mapping[str, Sequence[Any]] | None = None
    points: Sequence[Mapping[str, Any]] | None = None
    runs: int = 10
    seed: int = 0
    description: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.strip():
            raise ValueError(f"argument 'name' must be a non-empty string; got {self.name!r}")
        if not isinstance(self.base, CaseConfig):
            raise TypeError(f"argument 'base' must be a CaseConfig; got {self.base!r}")
        if isinstance(self.runs, bool) or not isinstance(self.runs, int) or self.runs < 1:
            raise ValueError(f"argument 'runs' must be a positive integer; got {self.runs!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"argument 'seed' must be a non-negative integer; got {self.seed!r}")
        check_config({"runs": self.runs, "seed": self.seed}, f"sweep {self.name!r}")
        axes: dict[str, tuple[Any, ...]] = {}
        if self.axes is not None:
            if not isinstance(self.axes, Mapping):
                raise TypeError(f"argument 'axes' must be a mapping; got {self.axes!r}")
            for name, values in self.axes.items():
                if isinstance(values, (str, bytes)) or not isinstance(values, Iterable):
                    raise ValueError(f"axis {name!r} must be a list of values; got {values!r}")
                vals = tuple(_normalise(name, v) for v in values)
                if not vals:
                    raise ValueError(f"axis {name!r} is empty; give at least one value")
                if len(set(map(repr, vals))) != len(vals):
                    raise ValueError(f"axis {name!r} repeats a value: {list(vals)!r}")
                axes[name] = vals
        points: list[dict[str, Any]] | None = None
        if self.points is not None:
            if isinstance(self.points, Mapping) or not isinstance(self.points, Sequence):
                raise TypeError(
                    f"argument 'points' must be a list of mappings; got {self.points!r}")
            if not self.points:
                raise ValueError("argument 'points' is empty; give at least one point or None")
            points = []
            for p in self.points:
                if not isinstance(p, Mapping):
                    raise TypeError(f"each point must be a mapping; got {p!r}")
                pn = {k: _normalise(k, v) for k, v in p.items()}
                overlap = sorted(set(pn) & set(axes))
                if overlap:
                    raise ValueError(f"parameter(s) {overlap} appear in both a point and the axes")
                points.append(pn)
        object.__setattr__(self, "axes", axes)
        object.__setattr__(self, "points", points)
        self.cells()  # validates every cell's configuration now, before anything runs

    def cells(self) -> list[Cell]:
        """Every cell of the sweep, in order (points slowest, then the axes in order)."""
        names = list(self.axes)
        grid = [dict(zip(names, combo, strict=True))
                for combo in itertools.product(*self.axes.values())] or [{}]
        pts = self.points or [{}]
        out, seen = [], {}
        base = replace(self.base, runs=1, seed=0, keep_data=False)
        for p in pts:
            for g in grid:
                params = {**p, **g}
                try:
                    cfg = replace(base, **params)
                except (ValueError, TypeError) as exc:
                    raise ValueError(f"sweep {self.name!r}, cell {params}: {exc}") from exc
                check_config(asdict(cfg), f"sweep {self.name!r}, cell {params or 'base'}")
                key = cell_key(cfg)
                if key in seen:
                    raise ValueError(
                        f"sweep {self.name!r}: cells {seen[key]} and {params} have the same "
                        "configuration"
                    )
                seen[key] = params
                out.append(Cell(len(out), key, params, cfg))
        return out

    def blocks(self, block: int) -> list[Block]:
        """The blocks of every cell: runs in chunks of at most ``block``."""
        return [Block(c, a, min(a + block, self.runs)) for c in self.cells()
                for a in range(0, self.runs, block)]

    @property
    def n_cells(self) -> int:
        return len(self.cells())

    def to_dict(self) -> dict[str, Any]:
        def jsonable(v: Any) -> Any:
            return list(v) if isinstance(v, tuple) else v

        return {
            "name": self.name,
            "base": _config_dict(self.base),
            "axes": {k: [jsonable(v) for v in vs] for k, vs in self.axes.items()},
            "points": None if self.points is None else [
                {k: jsonable(v) for k, v in p.items()} for p in self.points],
            "runs": self.runs,
            "seed": self.seed,
            "description": self.description,
        }

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> Sweep:
        """The sweep of :meth:`to_dict`'s form; a malformed mapping raises ``ValueError``
        naming the field."""
        if not isinstance(d, Mapping):
            raise ValueError(f"a sweep specification must be a mapping; got {type(d).__name__}")
        missing = [k for k in ("name", "base", "runs", "seed") if k not in d]
        if missing:
            raise ValueError(f"sweep specification lacks {missing}")
        base = d["base"]
        if not isinstance(base, Mapping):
            raise ValueError(f"sweep specification: 'base' must be a mapping; got {base!r}")
        unknown = sorted(set(base) - {f.name for f in fields(CaseConfig)})
        if unknown:
            raise ValueError(f"sweep specification: 'base' has unknown field(s) {unknown}")
        for key in ("runs", "seed"):
            if isinstance(d[key], bool) or not isinstance(d[key], int):
                raise ValueError(f"sweep specification: '{key}' must be an integer; got "
                                 f"{d[key]!r}")
        try:
            cfg = _config_from_dict(base)
        except TypeError as exc:
            raise ValueError(f"sweep specification: 'base': {exc}") from None
        return cls(name=d["name"], base=cfg, axes=d.get("axes") or None,
                   points=d.get("points"), runs=d["runs"], seed=d["seed"],
                   description=str(d.get("description", "")))

    def fingerprint(self) -> str:
        d = self.to_dict()
        d.pop("description")
        d["base"] = _config_dict(replace(self.base, runs=1, seed=0, keep_data=False))
        return hashlib.sha256(_canonical(d).encode()).hexdigest()

