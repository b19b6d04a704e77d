"""Golden outputs: what the estimator refactor of issue 19 must keep to the last bit.

Each case runs the filter (or the study) as a user would and reduces its outputs to
fingerprints: a SHA-256 of every output array's bytes (quaternion, bias, std, NIS, flags,
status, velocity, innovations, covariance where present), of the health record and of the
label and notes, plus every k-th sample of the float arrays (``DECIMATED`` samples per run)
so that a mismatch can say where and by how much the numbers moved.

``tests/test_goldens.py`` checks the filter cases and the quick study against
``tests/goldens/``; ``python benchmarks/goldens.py --write`` records them (only where a
change of numbers is intended: the commit says why), ``--check`` checks every case including
the default study (20 runs per case, seed 0; about two minutes, not part of the suite).

Bit-identical results are promised on one platform: the hashes are compared when this
machine's fingerprint (CPU model, numpy, scipy and numba versions) is the one the goldens were
recorded on; elsewhere (another CPU may round a compiled loop differently) the decimated
samples are compared to 1e-9 relative instead, and the test says so.
"""

from __future__ import annotations

import hashlib
import json
import os
import platform
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

GOLDEN_DIR = Path(__file__).resolve().parent / "goldens"
#: Samples kept per run of each float array for diagnosis.
DECIMATED = 200


def data_dir() -> Path:
    env = os.environ.get("DUALARC_SHARED_DATA")
    if env:
        return Path(env)
    root = Path(__file__).resolve().parents[1]
    return (root / ".." / "shared" / "data").resolve()


BROAD = {"02": "broad/02_undisturbed_slow_rotation_B.hdf5",
         "15": "broad/15_undisturbed_fast_translation_A.hdf5"}
PX4 = "px4/sample.ulg"


def fingerprint() -> dict[str, str]:
    """What decides whether compiled floating-point results can be bit-identical."""
    import numpy
    import scipy

    cpu = platform.processor()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        import numba

        nb = numba.__version__
    except ImportError:  # the pure-Python fallback rounds like numpy, not like LLVM
        nb = "none"
    return {"cpu": cpu, "machine": platform.machine(), "numpy": numpy.__version__,
            "scipy": scipy.__version__, "numba": nb}


def _digest(a: Any) -> str:
    if isinstance(a, np.ndarray):
        a = np.ascontiguousarray(a)
        head = f"{a.dtype.str}{a.shape}".encode()
        return hashlib.sha256(head + a.tobytes()).hexdigest()
    text = json.dumps(a, sort_keys=True, default=repr)
    return hashlib.sha256(text.encode()).hexdigest()


def _decimate(a: np.ndarray) -> np.ndarray:
    """Every k-th sample along axis 1 (B, N, ...), about ``DECIMATED`` per run."""
    n = a.shape[1]
    step = max(1, n // DECIMATED)
    return np.ascontiguousarray(a[:, ::step])


ARRAYS = ("quaternion", "bias", "std", "nis", "flags", "velocity", "innovations",
          "covariance")


def estimate_record(est: Any) -> tuple[dict[str, str], dict[str, np.ndarray]]:
    """``(hashes, decimated)`` of an attitude estimate."""
    hashes: dict[str, str] = {}
    dec: dict[str, np.ndarray] = {}
    for name in ARRAYS:
        a = getattr(est, name, None)
        if a is None:
            continue
        a = np.asarray(a)
        hashes[name] = _digest(a)
        if a.ndim >= 2 and a.shape[1] > 0 and a.dtype.kind == "f" and name != "covariance":
            dec[name] = _decimate(a)
    hashes["status"] = _digest(np.asarray(est.status))
    meta = est.metadata or {}
    hashes["health"] = _digest(meta.get("health"))
    hashes["label"] = _digest([est.label, meta.get("notes"), meta.get("models"),
                               meta.get("heading_from")])
    return hashes, dec


# --------------------------------------------------------------------------------------
# the cases
# --------------------------------------------------------------------------------------
def _sim_log(scenario: str, turbulence: Any, batch: int, seed: int = 0):
    from dualarc.plant.scenarios import run_scenario
    from dualarc.sensors.simulate import measure

    rng = np.random.default_rng(seed)
    traj = run_scenario(scenario, turbulence=turbulence, rng=rng, batch=batch)
    return measure(traj, "thesis", rng)


def _broad(key: str):
    from dualarc.readers import read_broad

    return read_broad(data_dir() / BROAD[key])


def _px4():
    from dualarc.readers import read_px4

    return read_px4(data_dir() / PX4)


def _case_turn60():
    from dualarc.estimators.filter import estimate

    return estimate(_sim_log("turn60", None, 1), innovations=True)


def _phase3(mode: str, acceleration: str = "none", covariance: str = "diag"):
    def run():
        from dualarc.estimators.filter import estimate, models_for

        log = _sim_log("phase3", True, 3)
        return estimate(log, *models_for(log, mode, acceleration), covariance=covariance)

    return run


def _real(read: Callable[[], Any]):
    def run():
        from dualarc.estimators.filter import estimate

        return estimate(read())

    return run


#: name -> (needs real data, runner)
FILTER_CASES: dict[str, tuple[str | None, Callable[[], Any]]] = {
    "turn60_calm_default": (None, _case_turn60),
    "phase3_severe_auto": (None, _phase3("auto", covariance="full")),
    "phase3_severe_gravity": (None, _phase3("gravity")),
    "phase3_severe_air_data": (None, _phase3("gravity", "air-data")),
    "phase3_severe_thesis": (None, _phase3("thesis")),
    "broad_02_default": (BROAD["02"], _real(lambda: _broad("02"))),
    "broad_15_default": (BROAD["15"], _real(lambda: _broad("15"))),
    "px4_sample_default": (PX4, _real(_px4)),
}


def study_record(folder: Path) -> dict[str, str]:
    """Hashes of a study report's ``tables/*.csv`` (full-precision numbers and labels)."""
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted((Path(folder) / "tables").glob("*.csv"))}


def golden_path(name: str) -> Path:
    return GOLDEN_DIR / f"{name}.json"


def load(name: str) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    rec = json.loads(golden_path(name).read_text())
    npz = GOLDEN_DIR / f"{name}.npz"
    dec = dict(np.load(npz)) if npz.exists() else {}
    return rec, dec


def save(name: str, hashes: dict[str, str], dec: dict[str, np.ndarray] | None = None) -> None:
    GOLDEN_DIR.mkdir(exist_ok=True)
    rec = {"fingerprint": fingerprint(), "hashes": hashes}
    golden_path(name).write_text(json.dumps(rec, indent=1, sort_keys=True) + "\n")
    if dec:
        np.savez_compressed(GOLDEN_DIR / f"{name}.npz", **dec)


def compare(name: str, hashes: dict[str, str], dec: dict[str, np.ndarray]) -> list[str]:
    """Differences from the stored golden ``name`` (empty: identical).  Exact hashes on the
    recording platform; elsewhere the decimated samples to 1e-9 relative (1e-12 absolute)."""
    rec, want = load(name)
    same_platform = rec["fingerprint"] == fingerprint()
    problems = []
    for key, h in rec["hashes"].items():
        if key not in hashes:
            problems.append(f"{name}: output {key!r} missing")
            continue
        if hashes[key] == h:
            continue
        if key in dec and key in want:
            a, b = dec[key], want[key]
            if a.shape != b.shape:
                problems.append(f"{name}: {key} shape {a.shape} != golden {b.shape}")
                continue
            with np.errstate(invalid="ignore"):
                d = np.abs(a - b)
            both_nan = np.isnan(a) & np.isnan(b)
            d = np.where(both_nan, 0.0, d)
            scale = np.maximum(np.abs(b), 1e-3)
            worst = float(np.nanmax(np.where(np.isnan(d), np.inf, d / scale)))
            where = np.unravel_index(int(np.argmax(np.where(np.isnan(d), np.inf, d / scale))),
                                     d.shape)
            if same_platform or worst > 1e-9:
                problems.append(f"{name}: {key} differs (largest relative difference "
                                f"{worst:.3g} at decimated index {tuple(int(i) for i in where)})")
        elif same_platform or key not in ("health", "flags", "status"):
            problems.append(f"{name}: {key} differs")
    for key in hashes:
        if key not in rec["hashes"]:
            problems.append(f"{name}: new output {key!r} not in the golden")
    return problems
