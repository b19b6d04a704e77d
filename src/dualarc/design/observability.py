r"""What an accelerometer array can observe, and how well: rank, null space, Cramer-Rao bounds.

The measurement model (:mod:`dualarc.sensors.geometry`, docs/thesis-deviations.md)
-------------------------------------------------------------------------------
A sensor at body position ``r_i`` with unit axis ``u_i`` reads
``y_i = u_i . (f + wdot x r_i + w x (w x r_i)) + noise``.  With
``w x (w x r) = w (w.r) - r |w|^2`` the reading is *linear* in twelve kinematic unknowns

    theta = [f_x, f_y, f_z, pdot, qdot, rdot, p^2, q^2, r^2, pq, pr, qr]

(:data:`QUANTITIES`), with the design row (:func:`design_matrix`)

    h_i = [u_i, r_i x u_i, r_x u_x - r.u, r_y u_y - r.u, r_z u_z - r.u,
           r_x u_y + r_y u_x, r_x u_z + r_z u_x, r_y u_z + r_z u_y].

:data:`QUANTITIES`, :data:`UNITS`, :data:`RATE_NAMES`, :func:`design_matrix` and
:func:`rate_product_jacobian` come from :mod:`dualarc.sensors.geometry` (the array's rate
estimator uses them too) and are imported here; :func:`rate_products` checks its argument and
calls the geometry's.

Treating the six rate products as free unknowns is exact for the linear problem; the products
of one rate vector satisfy extra (nonlinear) constraints, which :func:`rate_crb` uses by
estimating the rate itself.

What the analyser reports
-------------------------
* :func:`analyse`: the rank of ``H`` (M x 12), the quantities observable on their own (unit
  vector orthogonal to the null space), the null space as readable combinations
  (reduced row echelon form: ``"pdot"``, ``"pq"``, ``"p^2 - q^2"`` ...), the observable
  combinations, and the Cramer-Rao bound of every observable quantity: for an estimable
  function ``c.theta`` (``c`` in the row space) the bound is ``c^T J^+ c`` with
  ``J = H^T R^-1 H`` (``R = sigma^2 I`` or a diagonal of per-sensor variances), per sample and,
  for a constant quantity sampled at ``fs`` for ``T`` s, ``J fs T``.
* :func:`rate_crb`: the bound on the body rate itself from the centripetal terms at a sustained
  rate ``w`` (``wdot = 0``): unknowns ``f`` (optional) and the chosen rate components, Jacobian
  ``H_f`` and ``H_prod d(products)/dw``.  Where that information matrix is singular (for the
  thesis array at ``p = r = 0`` with ``p`` unknown: ``dy/dp`` involves ``pq``, ``pr``, both
  zero-weighted), it says which direction.  The bounds of docs/design.md (checked in
  ``tests/test_design.py``): 0.5 rad/s pure pitch, 26 arc + 3 centre: 12.6 deg/s per sample,
  0.40 deg/s after 10 s at 100 Hz; 26 arc only: 14.1 and 0.447 deg/s.
* :func:`sweep_radius`, :func:`sweep_count`: that bound against the arc radius and the number
  of sensors per arc (it scales as ``1/r_d`` and as ``1/sqrt(n)``).
* :func:`suggestions`: candidate additions (tangential sensors on each arc, lateral sensors at
  the ends of the longitudinal arc, all of them), each *verified* by rebuilding ``H``:
  rank before and after, which quantities become observable, and their bounds.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..sensors.array import AccelerometerArray, thesis_array
from ..sensors.errors import THESIS_ACCEL_NOISE_STD
from ..sensors.geometry import (
    QUANTITIES,
    RATE_NAMES,
    UNITS,
    design_matrix,
    rate_product_jacobian,
    resolve_array,
)
from ..sensors.geometry import rate_products as rate_products_of
from ..units import INCH
from ..validation import as_array, positive

__all__ = [
    "QUANTITIES",
    "RATE_NAMES",
    "UNITS",
    "ObservabilityReport",
    "RateBound",
    "Suggestion",
    "analyse",
    "axial_end_sensors",
    "combine",
    "crb",
    "design_matrix",
    "fisher_information",
    "lateral_end_sensors",
    "least_squares",
    "rate_crb",
    "rate_product_jacobian",
    "rate_products",
    "suggestions",
    "sweep_count",
    "sweep_radius",
    "tangential_sensors",
    "verify_suggestion",
]

#: Relative singular-value threshold for rank and null space.
RANK_TOL = 1e-9


def rate_products(omega: Any) -> np.ndarray:
    """``(..., 6)`` products ``[p^2, q^2, r^2, pq, pr, qr]`` of body rates ``(..., 3)``:
    :func:`dualarc.sensors.geometry.rate_products` of checked (finite) rates."""
    return rate_products_of(as_array("omega", omega, trailing=(3,)))


def _noise_vector(sigma, m: int) -> np.ndarray:
    s = np.asarray(sigma, dtype=float)
    if s.ndim == 0:
        s = np.full(m, float(s))
    if s.shape != (m,) or not np.all(np.isfinite(s)) or np.any(s <= 0):
        raise ValueError(
            f"argument 'sigma' must be a positive number or {m} positive numbers (m/s^2); "
            f"got {sigma!r}"
        )
    return s


def fisher_information(array: AccelerometerArray | str = "thesis",
                       sigma=THESIS_ACCEL_NOISE_STD) -> np.ndarray:
    """Per-sample Fisher information ``J = H^T R^-1 H`` (12 x 12) for white noise ``sigma``
    (m/s^2; a scalar or one value per sensor)."""
    H = design_matrix(array)
    w = 1.0 / _noise_vector(sigma, H.shape[0]) ** 2
    return H.T @ (w[:, None] * H)


def _null_space(H: np.ndarray, tol: float = RANK_TOL) -> tuple[int, np.ndarray, np.ndarray]:
    """Rank, orthonormal row-space basis (rank x n) and null-space basis (n x k) of ``H``."""
    _, s, vt = np.linalg.svd(H, full_matrices=True)
    smax = s[0] if s.size else 0.0
    rank = int(np.sum(s > tol * max(smax, 1e-300)))
    return rank, vt[:rank], vt[rank:].T


def _rref(A: np.ndarray, tol: float = 1e-9) -> np.ndarray:
    """Reduced row echelon form (rows with a unit pivot; zero rows dropped)."""
    A = np.array(A, dtype=float, copy=True)
    rows, cols = A.shape
    r = 0
    for c in range(cols):
        if r >= rows:
            break
        piv = r + int(np.argmax(np.abs(A[r:, c])))
        if abs(A[piv, c]) <= tol:
            continue
        A[[r, piv]] = A[[piv, r]]
        A[r] /= A[r, c]
        for i in range(rows):
            if i != r:
                A[i] -= A[i, c] * A[r]
        r += 1
    A = A[:r]
    A[np.abs(A) < tol] = 0.0
    return A


def _combination(row: np.ndarray, names: Sequence[str] = QUANTITIES) -> str:
    terms = []
    for coef, name in zip(row, names, strict=True):
        if coef == 0.0:
            continue
        mag = abs(coef)
        c = "" if abs(mag - 1.0) < 1e-9 else f"{mag:.4g} "
        sign = "-" if coef < 0 else "+"
        terms.append((sign, f"{c}{name}"))
    if not terms:
        return "0"
    text = ("-" if terms[0][0] == "-" else "") + terms[0][1]
    for sign, t in terms[1:]:
        text += f" {sign} {t}"
    return text


@dataclass(frozen=True)
class ObservabilityReport:
    """Result of :func:`analyse` (SI).

    ``rank`` of the ``(M, 12)`` design; ``observable`` / ``unobservable``: the quantities of
    :data:`QUANTITIES` observable on their own or not; ``null_combinations``: the unobservable
    directions in reduced row echelon form (each string is a combination of the quantities that
    leaves every reading unchanged); ``observable_combinations``: a basis of what *is*
    observable (reduced row echelon form of the row space); ``crb_per_sample``: one-sigma bound
    of each quantity per sample (``inf`` where unobservable); ``crb_after``: the same after
    ``duration`` s at ``rate_hz`` (constant quantities); ``sigma`` the noise (m/s^2).
    """

    M: int
    rank: int
    observable: tuple[str, ...]
    unobservable: tuple[str, ...]
    null_combinations: tuple[str, ...]
    observable_combinations: tuple[str, ...]
    null_space: np.ndarray
    crb_per_sample: dict[str, float]
    crb_after: dict[str, float]
    sigma: float
    rate_hz: float
    duration: float
    singular_values: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(0))

    @property
    def n_unknowns(self) -> int:
        return len(QUANTITIES)

    def summary(self) -> str:
        """A few lines of plain text."""
        lines = [f"rank {self.rank} of {self.n_unknowns} ({self.M} sensors)",
                 "observable: " + (", ".join(self.observable) or "none"),
                 "unobservable: " + (", ".join(self.unobservable) or "none")]
        if self.null_combinations:
            lines.append("unobservable directions: " + "; ".join(self.null_combinations))
        return "\n".join(lines)


def crb(array: AccelerometerArray | str = "thesis", sigma=THESIS_ACCEL_NOISE_STD, *,
        rate_hz: float = 100.0, duration: float = 1.0 / 100.0,
        quantities: Iterable[str] | None = None) -> dict[str, float]:
    """One-sigma Cramer-Rao bound of each quantity (``inf`` where unobservable) after
    ``duration`` s of samples at ``rate_hz`` (default: one sample), for constant quantities.

    Uses the pseudo-inverse: for an estimable ``e_j`` the bound ``e_j^T J^+ e_j`` does not depend
    on the unobservable directions.
    """
    rate_hz = positive("rate_hz", rate_hz, unit="Hz")
    duration = positive("duration", duration, unit="s")
    J = fisher_information(array, sigma)
    _, _, N = _null_space(design_matrix(array))
    n_samples = max(rate_hz * duration, 1.0)
    Jp = np.linalg.pinv(J, rcond=1e-12, hermitian=True)
    names = tuple(quantities) if quantities is not None else QUANTITIES
    out = {}
    for name in names:
        j = QUANTITIES.index(name)
        if N.size and np.linalg.norm(N[j]) > 1e-6:
            out[name] = float("inf")
        else:
            out[name] = float(np.sqrt(max(Jp[j, j], 0.0) / n_samples))
    return out


def analyse(array: AccelerometerArray | str = "thesis", sigma=THESIS_ACCEL_NOISE_STD, *,
            rate_hz: float = 100.0, duration: float = 10.0,
            tol: float = RANK_TOL) -> ObservabilityReport:
    """Rank, observable and unobservable quantities and their Cramer-Rao bounds."""
    a = resolve_array(array)
    H = design_matrix(a)
    _noise_vector(sigma, a.M)
    rank, rows, N = _null_space(H, tol)
    sv = np.linalg.svd(H, compute_uv=False)
    observable = tuple(q for j, q in enumerate(QUANTITIES)
                       if not (N.size and np.linalg.norm(N[j]) > 1e-6))
    unobservable = tuple(q for q in QUANTITIES if q not in observable)
    null_comb = tuple(_combination(r) for r in _rref(N.T)) if N.size else ()
    obs_comb = tuple(_combination(r) for r in _rref(rows)) if rows.size else ()
    per = crb(a, sigma, rate_hz=rate_hz, duration=1.0 / rate_hz)
    after = crb(a, sigma, rate_hz=rate_hz, duration=duration)
    s = np.asarray(sigma, dtype=float)
    return ObservabilityReport(
        M=a.M, rank=rank, observable=observable, unobservable=unobservable,
        null_combinations=null_comb, observable_combinations=obs_comb, null_space=N,
        crb_per_sample=per, crb_after=after,
        sigma=float(s) if s.ndim == 0 else float(np.sqrt(np.mean(s**2))),
        rate_hz=float(rate_hz), duration=float(duration), singular_values=sv)


def least_squares(array: AccelerometerArray | str, readings, sigma=THESIS_ACCEL_NOISE_STD,
                  tol: float = RANK_TOL) -> tuple[np.ndarray, np.ndarray]:
    """Weighted least-squares estimate of the observable quantities from readings ``(..., M)``.

    Returns ``(theta (..., 12), covariance (12, 12))``: the minimum-norm solution on the
    observable subspace (``J^+ H^T R^-1 y``), NaN in the columns of unobservable quantities, and
    its covariance ``J^+`` (the Cramer-Rao bound is attained: the model is linear-Gaussian).
    """
    a = resolve_array(array)
    H = design_matrix(a)
    y = as_array("readings", readings, trailing=(a.M,))
    w = 1.0 / _noise_vector(sigma, a.M) ** 2
    J = H.T @ (w[:, None] * H)
    Jp = np.linalg.pinv(J, rcond=1e-12, hermitian=True)
    theta = np.einsum("ij,...j->...i", Jp @ (H.T * w[None, :]), y)
    _, _, N = _null_space(H, tol)
    if N.size:
        bad = np.linalg.norm(N, axis=1) > 1e-6
        theta[..., bad] = np.nan
    return theta, Jp


# ----------------------------------------------------------------------------------------
# the rate itself
# ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class RateBound:
    """Result of :func:`rate_crb`: one-sigma bounds (rad/s) on the unknown rate components,
    per sample and after ``duration`` s at ``rate_hz``; ``singular`` True where the information
    matrix is singular, with ``singular_directions`` naming the unknowns (or combinations) that
    carry no information there; bounds of those are ``inf``."""

    omega: tuple[float, float, float]
    unknown: tuple[str, ...]
    f_unknown: bool
    per_sample: dict[str, float]
    after: dict[str, float]
    singular: bool
    singular_directions: tuple[str, ...]
    rate_hz: float
    duration: float
    information: np.ndarray = field(repr=False, default_factory=lambda: np.zeros((0, 0)))


def rate_crb(array: AccelerometerArray | str = "thesis", sigma=THESIS_ACCEL_NOISE_STD,
             omega=(0.0, 0.5, 0.0), *, unknown: Iterable[str] = ("q",), f_unknown: bool = True,
             rate_hz: float = 100.0, duration: float = 10.0) -> RateBound:
    """Cramer-Rao bound on body-rate components from the centripetal terms at a sustained rate.

    ``omega`` (rad/s) is the true, constant rate (``wdot = 0``, known); ``unknown`` the rate
    components estimated (the others known at their true values); ``f_unknown``: the specific
    force is estimated too (the usual case).  The information per sample is
    ``G^T R^-1 G`` with ``G = [H_f, H_prod dprod/dw]`` restricted to the unknowns; after ``T`` s
    at ``fs`` it is ``fs T`` times that (the rate and ``f`` held constant).
    """
    a = resolve_array(array)
    w = as_array("omega", omega, trailing=(3,), ndim=1)
    unknown = tuple(unknown)
    for u in unknown:
        if u not in RATE_NAMES:
            raise ValueError(f"argument 'unknown' must hold 'p', 'q' or 'r'; got {u!r}")
    rate_hz = positive("rate_hz", rate_hz, unit="Hz")
    duration = positive("duration", duration, unit="s")
    H = design_matrix(a)
    sig = _noise_vector(sigma, a.M)
    dprod = H[:, 6:12] @ rate_product_jacobian(w)  # (M, 3)
    cols, names = [], []
    if f_unknown:
        cols.append(H[:, 0:3])
        names += ["f_x", "f_y", "f_z"]
    idx = [RATE_NAMES.index(u) for u in unknown]
    cols.append(dprod[:, idx])
    names += list(unknown)
    G = np.concatenate(cols, axis=1)
    J = G.T @ (G / sig[:, None] ** 2)
    rank, _, N = _null_space(G, 1e-9)
    singular = rank < G.shape[1]
    sing_dirs: tuple[str, ...] = ()
    if singular:
        sing_dirs = tuple(_combination(r, names) for r in _rref(N.T))
    Jp = np.linalg.pinv(J, rcond=1e-12, hermitian=True)
    n_samples = rate_hz * duration
    per, after = {}, {}
    for u in unknown:
        j = names.index(u)
        if singular and np.linalg.norm(N[j]) > 1e-6:
            per[u] = after[u] = float("inf")
        else:
            per[u] = float(np.sqrt(max(Jp[j, j], 0.0)))
            after[u] = per[u] / float(np.sqrt(n_samples))
    return RateBound(omega=tuple(float(x) for x in w), unknown=unknown, f_unknown=f_unknown,
                     per_sample=per, after=after, singular=singular,
                     singular_directions=sing_dirs, rate_hz=float(rate_hz),
                     duration=float(duration), information=J)


def sweep_radius(radii: Iterable[float], *, n_per_arc: int = 13, centre: bool = True,
                 sigma: float = THESIS_ACCEL_NOISE_STD, omega=(0.0, 0.5, 0.0),
                 unknown: Iterable[str] = ("q",), rate_hz: float = 100.0,
                 duration: float = 10.0) -> dict[str, np.ndarray]:
    """:func:`rate_crb` of the first unknown for the thesis geometry at each radius (m).
    Returns ``radius``, ``per_sample`` and ``after`` arrays (rad/s)."""
    radii = np.asarray(list(radii), dtype=float)
    unknown = tuple(unknown)
    per, aft = [], []
    for rd in radii:
        b = rate_crb(thesis_array(n_per_arc, rd, centre=centre), sigma, omega, unknown=unknown,
                     rate_hz=rate_hz, duration=duration)
        per.append(b.per_sample[unknown[0]])
        aft.append(b.after[unknown[0]])
    return {"radius": radii, "per_sample": np.array(per), "after": np.array(aft)}


def sweep_count(counts: Iterable[int], *, radius: float = 3 * INCH, centre: bool = True,
                sigma: float = THESIS_ACCEL_NOISE_STD, omega=(0.0, 0.5, 0.0),
                unknown: Iterable[str] = ("q",), rate_hz: float = 100.0,
                duration: float = 10.0) -> dict[str, np.ndarray]:
    """:func:`rate_crb` of the first unknown for ``n`` sensors per arc (thesis geometry).
    Returns ``n_per_arc``, ``sensors`` (total), ``per_sample`` and ``after`` (rad/s)."""
    counts = [int(c) for c in counts]
    unknown = tuple(unknown)
    per, aft, tot = [], [], []
    for n in counts:
        arr = thesis_array(n, radius, centre=centre)
        b = rate_crb(arr, sigma, omega, unknown=unknown, rate_hz=rate_hz, duration=duration)
        per.append(b.per_sample[unknown[0]])
        aft.append(b.after[unknown[0]])
        tot.append(arr.M)
    return {"n_per_arc": np.array(counts), "sensors": np.array(tot),
            "per_sample": np.array(per), "after": np.array(aft)}


# ----------------------------------------------------------------------------------------
# suggestions, verified
# ----------------------------------------------------------------------------------------
def combine(base: AccelerometerArray, extra: AccelerometerArray,
            group: str = "added") -> AccelerometerArray:
    """``base`` with the sensors of ``extra`` appended (group ``group`` holds them)."""
    groups = {k: tuple(v) for k, v in base.groups.items()}
    groups[group] = tuple(range(base.M, base.M + extra.M))
    return AccelerometerArray(
        positions=np.concatenate([base.positions, extra.positions]),
        axes=np.concatenate([base.axes, extra.axes]),
        names=base.names + extra.names,
        groups=groups,
        arc_angles=dict(base.arc_angles),
        radius=base.radius,
    )


def tangential_sensors(array: AccelerometerArray, group: str,
                       indices: Iterable[int] | None = None,
                       prefix: str | None = None) -> AccelerometerArray:
    """Sensors at the positions of an arc group's sensors (all, or ``indices`` within the
    group), sensing along the arc's tangent ``t = n x e`` (``n`` the arc plane's normal,
    ``e`` the outward radial).  On the longitudinal arc (x-z plane) ``r x t = r_d e_y``: they
    sense ``qdot``; on the transverse arc (y-z plane) ``r x t = r_d e_x``: ``pdot``."""
    if group not in array.groups:
        raise ValueError(f"argument 'group' must name a group of the array; got {group!r}")
    idx = list(array.groups[group])
    if indices is not None:
        idx = [idx[i] for i in indices]
    pos = array.positions[idx]
    rad = np.linalg.norm(pos, axis=1)
    if np.any(rad <= 0):
        raise ValueError(f"group {group!r} has a sensor at the origin: no tangent")
    e = pos / rad[:, None]
    # the plane's normal from the group's spread (smallest singular direction of its points)
    all_pos = array.positions[list(array.groups[group])]
    _, _, vt = np.linalg.svd(all_pos)
    n = vt[-1]
    n = n * np.sign(n[np.argmax(np.abs(n))])
    # keep the right-hand sense that makes r x t = +r_d n with n along +y / +x
    t = np.cross(n, e)
    t /= np.linalg.norm(t, axis=1, keepdims=True)
    pre = prefix or ("t" + group[:3])
    width = max(2, len(str(len(idx))))
    names = tuple(f"{pre}{k + 1:0{width}d}" for k in range(len(idx)))
    return AccelerometerArray(positions=pos, axes=t, names=names)


def lateral_end_sensors(radius: float = 3 * INCH, prefix: str = "yend") -> AccelerometerArray:
    """Two sensors at the fore and aft ends of the longitudinal arc, ``(+-r_d, 0, 0)``, sensing
    body ``+y``: each reads ``f_y +- r_d (rdot + pq)``, so the pair observes ``rdot + pq``."""
    rd = positive("radius", radius, unit="m")
    pos = np.array([[rd, 0.0, 0.0], [-rd, 0.0, 0.0]])
    axes = np.array([[0.0, 1.0, 0.0], [0.0, 1.0, 0.0]])
    return AccelerometerArray(positions=pos, axes=axes, names=(f"{prefix}1", f"{prefix}2"))


def axial_end_sensors(radius: float = 3 * INCH, prefix: str = "xend") -> AccelerometerArray:
    """Two sensors at the ends of the transverse arc, ``(0, +-r_d, 0)``, sensing body ``+x``:
    each reads ``f_x -+ r_d (rdot - pq)``, so the pair observes ``rdot - pq``; with
    :func:`lateral_end_sensors` both ``rdot`` and ``pq``."""
    rd = positive("radius", radius, unit="m")
    pos = np.array([[0.0, rd, 0.0], [0.0, -rd, 0.0]])
    axes = np.array([[1.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    return AccelerometerArray(positions=pos, axes=axes, names=(f"{prefix}1", f"{prefix}2"))


def _stack(parts: Sequence[AccelerometerArray]) -> AccelerometerArray:
    return AccelerometerArray(positions=np.concatenate([p.positions for p in parts]),
                              axes=np.concatenate([p.axes for p in parts]),
                              names=sum((p.names for p in parts), ()))


@dataclass(frozen=True)
class Suggestion:
    """A candidate addition and what rebuilding the design showed: ``rank_before`` /
    ``rank_after``, ``newly_observable`` quantities, ``new_combinations`` (what became
    observable, as combinations, when it is not a single quantity), their bounds
    ``crb_per_sample`` and ``crb_after`` (SI), ``still_unobservable``, and ``verified`` (the
    rank went up)."""

    label: str
    added: int
    rank_before: int
    rank_after: int
    newly_observable: tuple[str, ...]
    new_combinations: tuple[str, ...]
    still_unobservable: tuple[str, ...]
    crb_per_sample: dict[str, float]
    crb_after: dict[str, float]
    array: AccelerometerArray = field(repr=False)

    @property
    def verified(self) -> bool:
        return self.rank_after > self.rank_before


def verify_suggestion(base: AccelerometerArray, extra: AccelerometerArray, label: str, *,
                      sigma: float = THESIS_ACCEL_NOISE_STD, rate_hz: float = 100.0,
                      duration: float = 10.0) -> Suggestion:
    """Append ``extra`` to ``base`` and compare the two designs."""
    before = analyse(base, sigma, rate_hz=rate_hz, duration=duration)
    arr = combine(base, extra, group=f"added_{len(base.groups)}")
    after = analyse(arr, sigma, rate_hz=rate_hz, duration=duration)
    new = tuple(q for q in after.observable if q not in before.observable)
    # what became observable: the part of the new row space orthogonal to the old one
    _, rows_b, _ = _null_space(design_matrix(base))
    _, rows_a, _ = _null_space(design_matrix(arr))
    resid = rows_a - (rows_a @ rows_b.T) @ rows_b
    rk, basis, _ = _null_space(resid)
    combos = tuple(_combination(r) for r in _rref(basis[:rk])) if rk else ()
    return Suggestion(label=label, added=extra.M, rank_before=before.rank, rank_after=after.rank,
                      newly_observable=new, new_combinations=combos,
                      still_unobservable=after.unobservable,
                      crb_per_sample={q: after.crb_per_sample[q] for q in new},
                      crb_after={q: after.crb_after[q] for q in new}, array=arr)


def suggestions(array: AccelerometerArray | str = "thesis", *,
                sigma: float = THESIS_ACCEL_NOISE_STD, rate_hz: float = 100.0,
                duration: float = 10.0) -> list[Suggestion]:
    """Candidate additions for an arc array, each verified with :func:`verify_suggestion`.

    For each arc group (``longitudinal``, ``transverse``): one tangential sensor at every arc
    position, and a single one at the arc's middle sensor; two lateral (+y) sensors at the ends
    of the longitudinal arc (``rdot + pq``), two axial (+x) sensors at the ends of the
    transverse arc (``rdot - pq``), both pairs; and the smallest full set (one tangential per
    arc and both pairs).  Arrays without arc groups get the pairs and a ring of six sensors at
    ``radius`` (or 3 in).
    """
    a = resolve_array(array)
    rd = a.radius or 3 * INCH
    cands: list[tuple[str, AccelerometerArray]] = []
    arcs = [g for g in ("longitudinal", "transverse") if g in a.groups]
    for g in arcs:
        n = len(a.groups[g])
        cands.append((f"tangential sensors at all {n} {g}-arc positions",
                      tangential_sensors(a, g)))
        cands.append((f"one tangential sensor at the middle of the {g} arc",
                      tangential_sensors(a, g, [n // 2], prefix="m" + g[:3])))
    lat = lateral_end_sensors(rd)
    ax = axial_end_sensors(rd)
    cands.append(("lateral (+y) sensors at the fore and aft ends of the longitudinal arc", lat))
    cands.append(("axial (+x) sensors at the two ends of the transverse arc", ax))
    cands.append(("both end pairs (4 sensors)", _stack([lat, ax])))
    if arcs:
        parts = [tangential_sensors(a, g, [len(a.groups[g]) // 2], prefix="m" + g[:3])
                 for g in arcs] + [lat, ax]
        label = (f"one tangential sensor at the middle of each arc plus both end pairs "
                 f"({len(parts) + 2} sensors)")
    else:
        ring = _ring(rd)
        cands.append(("a tangential ring of six sensors", ring))
        parts = [ring, lat, ax]
        label = "ring and both end pairs together"
    cands.append((label, _stack(parts)))
    return [verify_suggestion(a, extra, label, sigma=sigma, rate_hz=rate_hz, duration=duration)
            for label, extra in cands]


def _ring(rd: float) -> AccelerometerArray:
    """Six sensors at +-r_d on each body axis, each sensing along the next axis."""
    pos, axes, names = [], [], []
    for k in range(3):
        for s in (1.0, -1.0):
            p = np.zeros(3)
            p[k] = s * rd
            u = np.zeros(3)
            u[(k + 1) % 3] = 1.0
            pos.append(p)
            axes.append(u)
            names.append(f"ring{len(names) + 1}")
    return AccelerometerArray(positions=np.array(pos), axes=np.array(axes), names=tuple(names))


def describe_array(array: AccelerometerArray) -> dict[str, Any]:
    """Counts by group and the radius, for reports."""
    return {"sensors": array.M, "groups": {k: len(v) for k, v in array.groups.items()},
            "radius_m": array.radius,
            "radius_in": None if array.radius is None else array.radius / INCH}
