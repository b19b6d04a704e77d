"""Figures of a study report, in the spirit of thesis Chapter 4.

Every figure is drawn from run 0 of the cases that kept their data (the nominal cases of
:func:`dualarc.studies.study.run_nominal`, the extended case of ``run_extended``).  Each
function takes the case(s) and an output folder, saves one PNG and returns its path, or
``None`` where the case lacks the data the figure needs.  :func:`make_figures` draws them all
and returns :class:`FigureInfo` records (path, title, caption) for the report.

matplotlib (the optional extra ``plot``) is imported inside the functions and used through
its object-oriented API with the Agg canvas, so the global backend of a caller is never
touched.  :func:`matplotlib_available` says whether figures can be drawn.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..units import G0, to_deg, to_ft

__all__ = [
    "STYLE",
    "TRUTH_STYLE",
    "FigureInfo",
    "accelerometer_readings",
    "attitude_tracking",
    "bias_estimation",
    "case_tag",
    "case_title",
    "complementary_filter_triggers",
    "dead_reckoning_error",
    "error_bounds",
    "imposed_loads",
    "make_figures",
    "matplotlib_available",
    "turbulence_inputs",
    "unwrapped_deg",
]

#: 110 dpi: the figures are 1100 to 1650 px wide, shown at (nearly) their size in the HTML
DPI = 110
_SCENARIO_ORDER = ("phase1", "phase2", "phase3")
_PHASE = {"phase1": "I", "phase2": "II", "phase3": "III"}

#: How the estimates appear in the figures: key -> (legend name, line style).  The truth is
#: a wide light-grey band drawn first; the TRUTH-FED estimates (which follow it closely) are
#: drawn last, dashed or dash-dotted in strong colours, so that they show on top of it.
STYLE: dict[str, tuple[str, dict[str, Any]]] = {
    "ekf": ("thesis EKF [TRUTH-FED]", {"color": "tab:red", "ls": "--", "lw": 1.6, "zorder": 5}),
    "mekf_none": ("MEKF, no acceleration model", {"color": "tab:blue", "lw": 1.1, "zorder": 3}),
    "mekf_air_data": ("MEKF, air-data acceleration",
                      {"color": "tab:orange", "lw": 1.1, "zorder": 3}),
    "mekf_gnss": ("MEKF/INS, GNSS velocity", {"color": "tab:green", "lw": 1.3, "zorder": 3}),
    "mekf_reference": ("MEKF, true acceleration [TRUTH-FED]",
                       {"color": "tab:brown", "ls": "-.", "lw": 1.6, "zorder": 5}),
    "filter_auto": ("dualarc filter, default models",
                    {"color": "tab:purple", "lw": 1.1, "zorder": 3}),
}
TRUTH_STYLE = {"color": "0.55", "lw": 4.0, "alpha": 0.45, "zorder": 1,
                "solid_capstyle": "butt"}


def unwrapped_deg(angle_rad: Any) -> np.ndarray:
    """An angle history in degrees without the jumps of 360 deg where it wraps (a roll near
    +-180 deg is drawn as one line, not as a comb between +180 and -180)."""
    a = np.asarray(angle_rad, dtype=float)
    out = np.full(a.shape, np.nan)
    ok = np.isfinite(a)
    if ok.any():
        out[ok] = np.unwrap(a[ok], axis=0)
    return to_deg(out)


def _wrapped_error_deg(est_rad: Any, true_rad: Any) -> np.ndarray:
    """Estimate minus truth (deg), wrapped to [-180, 180)."""
    d = np.asarray(est_rad, dtype=float) - np.asarray(true_rad, dtype=float)
    return to_deg(np.angle(np.exp(1j * d)))


@dataclass(frozen=True)
class FigureInfo:
    """One saved figure: where it is, what it shows."""

    path: Path
    kind: str
    section: str
    title: str
    caption: str


def matplotlib_available() -> bool:
    """True when matplotlib can be imported (figures can be drawn)."""
    try:
        import matplotlib  # noqa: F401
        from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: F401
    except ImportError:
        return False
    return True


# --------------------------------------------------------------------------- helpers


def case_tag(case) -> str:
    """File-name tag of a case: ``<study>_<scenario>_<calm|turb>``."""
    c = case.config
    return f"{c.study}_{c.scenario}_{'turb' if c.turbulence else 'calm'}"


def case_title(case) -> str:
    """Readable name of a case, e.g. ``Phase II, turbulence``."""
    c = case.config
    name = f"Phase {_PHASE.get(c.scenario, c.scenario)}, "
    name += "turbulence" if c.turbulence else "no turbulence"
    if c.study != "nominal":
        name += f" ({c.study})"
    return name


def _new_figure(nrows: int, ncols: int, *, width: float = 10.0, height: float = 2.6,
                sharex: bool = True):
    """A figure without a layout engine (constrained layout costs more than drawing here):
    :func:`_layout` places the axes, with room for a legend strip above them."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, max(2.6, height * nrows + 0.8)), dpi=DPI)
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, ncols, sharex=sharex, squeeze=False)
    for ax in axes.flat:
        ax.grid(True, lw=0.4, alpha=0.5)
        ax.tick_params(labelsize=10)
    return fig, axes


#: Margins (inches): left for two-line axis labels, bottom for the time axis, the title.
_LEFT_IN, _RIGHT_IN, _BOTTOM_IN, _TITLE_IN, _LEGEND_ROW_IN = 1.05, 0.25, 0.6, 0.5, 0.25


def _legend_entries(axes) -> tuple[list, list[str]]:
    """Unique (handle, label) pairs of every axes, in drawing order."""
    handles, labels = [], []
    for ax in np.ravel(axes):
        if not ax.get_visible():
            continue
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            if lab not in labels and not lab.startswith("_"):
                handles.append(h)
                labels.append(lab)
    return handles, labels


def _layout(fig, axes, *, ncol: int = 3, right_in: float = _RIGHT_IN,
            titled_axes: bool = False) -> None:
    """Place the axes by fixed margins and put one legend for the whole figure in a strip
    between the title and the axes, so that no legend covers data."""
    w, h = fig.get_size_inches()
    handles, labels = _legend_entries(axes)
    rows = -(-len(labels) // ncol) if labels else 0
    top_in = _TITLE_IN + rows * _LEGEND_ROW_IN + (0.32 if titled_axes else 0.1)
    nrows = np.shape(axes)[0]
    fig.subplots_adjust(left=_LEFT_IN / w, right=1 - right_in / w, bottom=_BOTTOM_IN / h,
                        top=1 - top_in / h,
                        hspace=(0.45 if titled_axes else 0.18) * (1 if nrows > 1 else 0),
                        wspace=0.28)
    if labels:
        fig.legend(handles, labels, loc="upper center", ncol=ncol, fontsize=9,
                   frameon=False, bbox_to_anchor=(0.5, 1 - (_TITLE_IN - 0.05) / h),
                   handlelength=2.2, columnspacing=1.4)


def _save(fig, out_dir: Path, name: str) -> Path:
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / f"{name}.png"
    try:  # a 256-colour palette PNG: a third of the size, the same to the eye
        from PIL import Image

        fig.canvas.draw()
        rgba = np.asarray(fig.canvas.buffer_rgba())
        image = Image.fromarray(np.ascontiguousarray(rgba[..., :3]))
        image.quantize(colors=256, method=Image.Quantize.FASTOCTREE).save(path, "PNG")
    except (ImportError, AttributeError, ValueError):
        fig.savefig(path, dpi=DPI)
    return path


def _has(data: dict[str, Any], *keys: str) -> bool:
    return all(data.get(k) is not None for k in keys)


def _time(case) -> np.ndarray:
    d = case.data
    if d.get("time") is not None:
        return np.asarray(d["time"], dtype=float)
    return np.asarray(d["traj"].time, dtype=float)


def _estimates(data: dict[str, Any]) -> list[tuple[str, dict[str, Any]]]:
    return [(k, data[k]) for k in STYLE if isinstance(data.get(k), dict)]


def _grid_positions(cases: Sequence[Any]) -> tuple[dict[int, tuple[int, int]], int, int]:
    """Place cases on a grid: one row per scenario, one column per turbulence setting."""
    scen = sorted({c.config.scenario for c in cases},
                  key=lambda s: (_SCENARIO_ORDER.index(s) if s in _SCENARIO_ORDER else 99, s))
    turb = sorted({bool(c.config.turbulence) for c in cases})
    pos = {}
    for i, c in enumerate(cases):
        pos[i] = (scen.index(c.config.scenario), turb.index(bool(c.config.turbulence)))
    return pos, len(scen), len(turb)


def _grid_figure(cases, draw: Callable[[Any, Any], None], *, height: float = 2.4,
                 ncol: int = 4):
    pos, nrows, ncols = _grid_positions(cases)
    fig, axes = _new_figure(nrows, ncols, width=max(10.0, 5.0 * ncols + 1.0), height=height,
                            sharex=False)
    used = set()
    for i, c in enumerate(cases):
        r, k = pos[i]
        if (r, k) in used:  # two cases on one cell (several studies): keep the first
            continue
        used.add((r, k))
        ax = axes[r, k]
        draw(c, ax)
        ax.set_title(case_title(c), fontsize=11)
    for r in range(nrows):
        for k in range(ncols):
            if (r, k) not in used:
                axes[r, k].set_visible(False)
    for ax in axes[-1, :]:
        ax.set_xlabel("time (s)", fontsize=10)
    _layout(fig, axes, ncol=ncol, titled_axes=True)
    return fig


# --------------------------------------------------------------------------- figures


def attitude_tracking(case, out_dir) -> Path | None:
    """True pitch and roll against the thesis EKF (TRUTH-FED) and the honest MEKF modes: each
    angle (unwrapped, :func:`unwrapped_deg`), and below it the error, estimate minus truth,
    where the estimates that follow the truth (the TRUTH-FED ones) stay visible."""
    d = case.data
    if not _has(d, "traj"):
        return None
    t = _time(case)
    true_e = np.asarray(d["traj"].euler[0], dtype=float)
    fig, axes = _new_figure(4, 1, height=2.2)
    panels = ((axes[0, 0], axes[1, 0], 1, "pitch"), (axes[2, 0], axes[3, 0], 0, "roll"))
    for ax, ax_err, idx, name in panels:
        truth = unwrapped_deg(true_e[:, idx])
        ax.plot(t, truth, label="truth", **TRUTH_STYLE)
        ax_err.axhline(0.0, **{**TRUTH_STYLE, "lw": 2.0})
        errs = []
        for key, est in _estimates(d):
            label, style = STYLE[key]
            err = _wrapped_error_deg(np.asarray(est["euler"], dtype=float)[:, idx],
                                     true_e[:, idx])
            ax.plot(t, truth + err, label=label, **style)  # on the truth's branch of 360 deg
            ax_err.plot(t, err, **style)
            errs.append(err)
        _error_limits(ax_err, errs)
        ax.set_ylabel(f"{name} (deg)", fontsize=10)
        ax_err.set_ylabel(f"{name} error\n(deg)", fontsize=10)
    axes[-1, 0].set_xlabel("time (s)", fontsize=10)
    _layout(fig, axes, ncol=3)
    fig.suptitle(f"Attitude tracking, {case_title(case)} (run 0)", fontsize=13)
    return _save(fig, out_dir, f"attitude_{case_tag(case)}")


def _error_limits(ax, errs: list[np.ndarray]) -> None:
    """Symmetric limits of an error panel that an initial transient does not flatten."""
    finite = np.concatenate([np.abs(e[np.isfinite(e)]) for e in errs]) if errs else np.array([])
    if finite.size:
        lim = float(np.percentile(finite, 99.5)) * 1.15
        if np.isfinite(lim) and lim > 0:
            ax.set_ylim(-lim, lim)


def bias_estimation(case, out_dir) -> Path | None:
    """True rate-gyro bias (p and q axes) against the estimates."""
    d = case.data
    if not _has(d, "true_bias") or not _estimates(d):
        return None
    t = _time(case)
    tb = to_deg(np.asarray(d["true_bias"]))
    fig, axes = _new_figure(2, 1)
    for ax, idx, name in ((axes[0, 0], 0, "p (roll-rate) bias"),
                          (axes[1, 0], 1, "q (pitch-rate) bias")):
        ax.plot(t, tb[:, idx], label="truth", **TRUTH_STYLE)
        for key, est in _estimates(d):
            label, style = STYLE[key]
            ax.plot(t, to_deg(np.asarray(est["bias"])[:, idx]), label=label, **style)
        ax.set_ylabel(f"{name}\n(deg/s)", fontsize=10)
    axes[-1, 0].set_xlabel("time (s)", fontsize=10)
    _layout(fig, axes, ncol=3)
    fig.suptitle(f"Rate-gyro bias estimation, {case_title(case)} (run 0)", fontsize=13)
    return _save(fig, out_dir, f"bias_{case_tag(case)}")


def _euler_error_and_sigma(est: dict[str, Any], true_euler: np.ndarray):
    """Roll and pitch errors (rad, wrapped) and their one-sigma from the filter covariance.

    The body-frame error covariance maps to Euler angles through the rows of Eq 2.22:
    ``d phi = dx + (sin phi dy + cos phi dz) tan theta``, ``d theta = cos phi dy - sin phi dz``.
    (Plotting the body-frame rotation vector instead would mix in the unobservable heading
    error, which is huge for the thesis's P0 = 1e9.)
    """
    e = np.asarray(est["euler"], dtype=float)
    err = np.angle(np.exp(1j * (e[:, :2] - true_euler[:, :2])))
    phi, theta = e[:, 0], e[:, 1]
    J = np.zeros((e.shape[0], 2, 3))
    J[:, 0, 0] = 1.0
    J[:, 0, 1] = np.sin(phi) * np.tan(theta)
    J[:, 0, 2] = np.cos(phi) * np.tan(theta)
    J[:, 1, 1] = np.cos(phi)
    J[:, 1, 2] = -np.sin(phi)
    if "cov_attitude" in est:
        P = np.asarray(est["cov_attitude"], dtype=float)
    else:
        s = np.asarray(est["std"], dtype=float)[:, :3]
        P = np.einsum("ni,ij->nij", s**2, np.eye(3))
    cov = np.einsum("nij,njk,nlk->nil", J, P, J)
    sig = np.sqrt(np.maximum(np.stack([cov[:, 0, 0], cov[:, 1, 1]], axis=1), 0.0))
    return err, sig


def error_bounds(case, out_dir, estimators: Sequence[str] = ("ekf", "mekf_gnss")
                 ) -> Path | None:
    """Estimation error with the filter's own +/-1 and +/-3 sigma bounds (thesis Figs 4.39).

    Roll and pitch errors against the covariance mapped to Euler angles
    (:func:`_euler_error_and_sigma`); bias error ``b_true - b_hat`` (p, q) against
    ``std[:, 3:5]``.
    """
    d = case.data
    keys = [k for k in estimators if isinstance(d.get(k), dict)]
    if not keys or not _has(d, "traj", "true_bias"):
        return None
    t = _time(case)
    true_e = np.asarray(d["traj"].euler[0], dtype=float)
    tb = np.asarray(d["true_bias"], dtype=float)
    fig, axes = _new_figure(4, len(keys), width=max(10.0, 5.2 * len(keys) + 0.6),
                            height=2.2)
    rows = (("roll error", "deg", 0, False), ("pitch error", "deg", 1, False),
            ("p bias error", "deg/s", 0, True), ("q bias error", "deg/s", 1, True))
    for k, key in enumerate(keys):
        est = d[key]
        std = np.asarray(est["std"], dtype=float)
        att, att_sig = _euler_error_and_sigma(est, true_e)
        berr = tb - np.asarray(est["bias"], dtype=float)
        for r, (name, unit, i, is_bias) in enumerate(rows):
            ax = axes[r, k]
            err = berr[:, i] if is_bias else att[:, i]
            sig = std[:, 3 + i] if is_bias else att_sig[:, i]
            err, sig = to_deg(err), to_deg(sig)
            ax.fill_between(t, -3 * sig, 3 * sig, color="tab:blue", alpha=0.12,
                            label="±3σ", lw=0)
            ax.fill_between(t, -sig, sig, color="tab:blue", alpha=0.28, label="±1σ", lw=0)
            ax.plot(t, err, color="black", lw=0.9, label="error")
            inside = np.mean(np.abs(err) <= 3 * sig) if np.all(np.isfinite(sig)) else np.nan
            ax.set_title(f"{100 * inside:.0f}% inside 3σ", loc="right", fontsize=9, pad=2)
            finite = np.abs(err[np.isfinite(err)])
            if finite.size:  # keep the initial transient from flattening the plot
                lim = max(np.percentile(finite, 99.5), np.nanmedian(3 * sig)) * 1.6
                if np.isfinite(lim) and lim > 0:
                    ax.set_ylim(-lim, lim)
            ax.set_ylabel(f"{name}\n({unit})", fontsize=10)
            if r == 0:
                ax.set_title(STYLE.get(key, (key,))[0], fontsize=11, loc="left", pad=2)
    for ax in axes[-1, :]:
        ax.set_xlabel("time (s)", fontsize=10)
    _layout(fig, axes, ncol=3, titled_axes=True)
    fig.suptitle(f"Estimation error and covariance bounds, {case_title(case)} (run 0)",
                 fontsize=13)
    return _save(fig, out_dir, f"error_bounds_{case_tag(case)}")


def accelerometer_readings(case, out_dir) -> Path | None:
    """The longitudinal and transverse arc readings (g; 13 each on the thesis device)."""
    d = case.data
    if not _has(d, "log_array", "geometry"):
        return None
    groups = getattr(d["geometry"], "groups", {}) or {}
    arcs = [(g, tuple(groups[g])) for g in ("longitudinal", "transverse") if groups.get(g)]
    if not arcs:
        return None
    from matplotlib import colormaps
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize

    t = _time(case)
    y = np.asarray(d["log_array"], dtype=float) / G0
    angles = getattr(d["geometry"], "arc_angles", {}) or {}
    fig, axes = _new_figure(len(arcs), 1, height=2.6)
    _layout(fig, axes, right_in=1.1)
    cmap = colormaps["viridis"]
    for ax, (group, idx) in zip(axes[:, 0], arcs, strict=True):
        ang = angles.get(group)
        ang = (np.degrees(np.asarray(ang, dtype=float)) if ang is not None
               and len(ang) == len(idx) else np.arange(len(idx), dtype=float))
        norm = Normalize(float(np.min(ang)), float(np.max(ang)) if len(idx) > 1 else 1.0)
        for j, i in enumerate(idx):
            ax.plot(t, y[:, i], color=cmap(norm(ang[j])), lw=0.7)
        ax.set_ylabel(f"{group} arc (g)", fontsize=10)
        # the sensors by colour: a colour bar of their arc angle instead of a legend of 13
        sym = "θ" if group == "longitudinal" else "φ"
        what = (f"arc angle {sym}_i (deg)" if group in angles else "sensor index")
        cb = fig.colorbar(ScalarMappable(norm=norm, cmap=cmap), ax=ax, pad=0.015,
                          fraction=0.05, aspect=14)
        cb.set_label(what, fontsize=9)
        cb.ax.tick_params(labelsize=9)
    axes[-1, 0].set_xlabel("time (s)", fontsize=10)
    fig.suptitle(f"Accelerometer readings of both arcs, {case_title(case)} (run 0)",
                 fontsize=13)
    return _save(fig, out_dir, f"accelerometers_{case_tag(case)}")


def imposed_loads(cases, out_dir) -> Path | None:
    """Imposed loads of the signal-differencing array (x, z, y, z_t, in g), one panel a case.

    TRUTH-FED: the loads are computed given the reference attitude, and the study's
    signal-differencing array is fed the true attitude (``reference="truth"``)."""
    cases = [c for c in cases if c.data.get("arr_sd") is not None
             and len(c.data["arr_sd"]) > 2 and c.data["arr_sd"][2]]
    if not cases:
        return None

    def draw(c, ax):
        t = _time(c)
        loads = c.data["arr_sd"][2]
        styles = {"x": {"lw": 0.9}, "z": {"lw": 2.2, "alpha": 0.5}, "y": {"lw": 0.9},
                  "z_t": {"lw": 0.9, "ls": "--"}}
        for key, style in styles.items():
            if key in loads:
                ax.plot(t, np.asarray(loads[key], dtype=float), label=key, **style)
        ax.set_ylabel("load (g)", fontsize=10)

    fig = _grid_figure(cases, draw, ncol=4)
    fig.suptitle("Imposed loads from signal differencing [TRUTH-FED: reference attitude = "
                 "truth] (run 0)", fontsize=13)
    return _save(fig, out_dir, "loads")


def turbulence_inputs(cases, out_dir) -> Path | None:
    """Gust velocities (u, v, w, ft/s, body axes) of the turbulent cases."""
    cases = [c for c in cases if c.config.turbulence and _has(c.data, "traj")]
    if not cases:
        return None
    fig, axes = _new_figure(len(cases), 1, height=2.4)
    for ax, c in zip(axes[:, 0], cases, strict=True):
        t = _time(c)
        g = to_ft(np.asarray(c.data["traj"].gust_velocity[0], dtype=float))
        for i, name in enumerate(("u_g", "v_g", "w_g")):
            ax.plot(t, g[:, i], lw=0.8, label=name)
        ax.set_ylabel("gust (ft/s)", fontsize=10)
        ax.set_title(case_title(c), fontsize=11)
    axes[-1, 0].set_xlabel("time (s)", fontsize=10)
    _layout(fig, axes, ncol=3, titled_axes=True)
    fig.suptitle("Turbulence inputs: body-axis gust velocity (run 0)", fontsize=13)
    return _save(fig, out_dir, "turbulence")


def complementary_filter_triggers(case, out_dir) -> Path | None:
    """Complementary-filter pitch and roll with the dynamic-trigger events marked."""
    d = case.data
    cf = d.get("complementary_filter")
    if cf is None or not _has(d, "traj"):
        return None
    t = np.asarray(getattr(cf, "time", _time(case)), dtype=float)
    true_e = np.asarray(d["traj"].euler[0], dtype=float)
    fig, axes = _new_figure(2, 1)
    arr = d.get("arr_sd")
    panels = ((axes[0, 0], "pitch", 1, cf.pitch, cf.trigger_lon, "trigger_pitch",
               "longitudinal", 0),
              (axes[1, 0], "roll", 0, cf.roll, cf.trigger_lat, "trigger_roll", "transverse", 1))
    for ax, name, idx, est, trig, trig_value, arc, arr_idx in panels:
        ax.plot(t, unwrapped_deg(true_e[:, idx]), label="truth", **TRUTH_STYLE)
        if arr is not None:  # equal to the truth (the identity map): dashed, on top of it
            ax.plot(t, unwrapped_deg(np.asarray(arr[arr_idx], dtype=float)),
                    color="tab:purple", lw=1.3, ls=(0, (4, 3)), zorder=5,
                    label="array (signal differencing) [TRUTH-FED]")
        ax.plot(t, unwrapped_deg(np.asarray(est)[0]), color="tab:red", lw=1.2, zorder=4,
                label="complementary filter")
        fired = np.flatnonzero(np.asarray(trig)[0] >= 0)
        if fired.size:
            values = getattr(cf, trig_value, None)
            yv = (unwrapped_deg(np.asarray(values)[0])[fired] if values is not None
                  else unwrapped_deg(np.asarray(est)[0])[fired])
            ax.plot(t[fired], yv, "v", color="tab:green", ms=6, zorder=6,
                    label=f"{arc} triggers ({fired.size})")
            ax.vlines(t[fired][:200], 0.0, 1.0, transform=ax.get_xaxis_transform(),
                      color="tab:green", lw=0.4, alpha=0.35)
        else:
            ax.text(0.01, 0.05, f"no {arc} trigger fired", transform=ax.transAxes,
                    fontsize=9)
        ax.set_ylabel(f"{name} (deg)", fontsize=10)
    axes[-1, 0].set_xlabel("time (s)", fontsize=10)
    _layout(fig, axes, ncol=3)
    fig.suptitle(f"Complementary filter with dynamic triggering [TRUTH-FED array input], "
                 f"{case_title(case)} (run 0)", fontsize=13)
    return _save(fig, out_dir, f"complementary_{case_tag(case)}")


def dead_reckoning_error(cases, out_dir) -> Path | None:
    """Inertial position error of dead reckoning (ft, NED x, y, z), one panel a case."""
    cases = [c for c in cases if c.data.get("dead_reckoning") is not None
             and _has(c.data, "traj")]
    if not cases:
        return None

    def draw(c, ax):
        t = _time(c)
        est = np.asarray(c.data["dead_reckoning"].position_ned, dtype=float)
        est = est[0] if est.ndim == 3 else est
        err = to_ft(est - np.asarray(c.data["traj"].position_ned[0], dtype=float))
        for i, name in enumerate(("north (x)", "east (y)", "down (z)")):
            ax.plot(t, err[:, i], lw=0.9, label=name)
        ax.set_ylabel("position error (ft)", fontsize=10)

    fig = _grid_figure(cases, draw, ncol=3)
    fig.suptitle("Dead-reckoning position error with the thesis EKF attitude [TRUTH-FED] "
                 "(run 0)", fontsize=13)
    return _save(fig, out_dir, "dead_reckoning")


# --------------------------------------------------------------------------- all


_PER_CASE = (
    ("attitude", attitude_tracking, "Attitude tracking",
     "True pitch and roll (wide grey band, unwrapped: no jump of 360 deg near ±180) against "
     "the thesis EKF (red dashed, TRUTH-FED: its array measurement is the true attitude) and "
     "the MEKF modes; the MEKF given the true acceleration (brown dash-dot) is TRUTH-FED too, "
     "an upper bound. Below each angle its error, estimate minus truth, where the estimates "
     "that follow the truth closely stay visible."),
    ("bias", bias_estimation, "Bias estimation",
     "True rate-gyro bias on the p and q axes against each filter's bias estimate."),
    ("error_bounds", error_bounds, "Estimation error and covariance bounds",
     "Estimation error (black) with the filter's own ±1σ (dark band) and ±3σ (light band) "
     "bounds, for the thesis EKF (TRUTH-FED) and the GNSS-aided MEKF. Attitude error is the "
     "body-axis rotation vector of q̂⁻¹⊗q about x (≈ roll) and y (≈ pitch)."),
    ("accelerometers", accelerometer_readings, "Accelerometer readings",
     "Readings of the longitudinal and transverse arc accelerometers (13 each on the thesis's "
     "device), in g, noise and errors included."),
    ("complementary", complementary_filter_triggers, "Complementary filter",
     "Complementary filter (Eq 4.41) on the TRUTH-FED signal-differencing array, with the "
     "dynamic-trigger events marked (triangles at the attitude each trigger implied); the "
     "array's output equals the truth, drawn dashed on top of the grey truth band."),
)
_GRIDS = (
    ("loads", imposed_loads, "Imposed loads (TRUTH-FED)",
     "TRUTH-FED: imposed loads x, z (longitudinal arc) and y, z_t (transverse arc) from signal "
     "differencing, in g, computed given the true attitude as the reference (the thesis's "
     "array pipeline); a flight computer would not have it."),
    ("turbulence", turbulence_inputs, "Turbulence inputs",
     "Body-axis gust velocities u, v, w (ft/s) of the turbulent cases (MIL-F-8785C)."),
    ("dead_reckoning", dead_reckoning_error, "Inertial position error",
     "Dead-reckoning position error (ft) with the thesis EKF attitude (TRUTH-FED), "
     "bias-corrected gyro, initial velocity and heading from the truth (Table 4.43)."),
)


def _attempt(figures, notes, kind, section, title, caption, fn, *args) -> None:
    try:
        path = fn(*args)
    except Exception as exc:  # one broken figure must not lose the report
        notes.append(f"figure {kind} ({title}) failed: {type(exc).__name__}: {exc}")
        return
    if path is not None:
        figures.append(FigureInfo(Path(path), kind, section, title, caption))


def _figure_job(job) -> tuple[list[FigureInfo], list[str]]:
    """Draw one job of :func:`make_figures`: every per-case figure of one case, or one grid
    figure of all cases (module level: runs in a worker process)."""
    import signal

    try:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    except ValueError:
        pass
    what, payload, out_dir = job
    figures: list[FigureInfo] = []
    notes: list[str] = []
    if what == "case":
        for kind, fn, title, caption in _PER_CASE:
            _attempt(figures, notes, kind, title, f"{title}, {case_title(payload)}", caption,
                     fn, payload, out_dir)
    else:
        kind, fn, title, caption = next(g for g in _GRIDS if g[0] == what)
        _attempt(figures, notes, kind, title, title, caption, fn, payload, out_dir)
    return figures, notes


def figure_jobs(cases, out_dir) -> list[tuple]:
    """The jobs of :func:`make_figures` (one per case, one per grid figure)."""
    cases = [c for c in cases if getattr(c, "data", None) and c.data.get("traj") is not None]
    out_dir = Path(out_dir)
    return ([("case", c, out_dir) for c in cases]
            + ([(kind, cases, out_dir) for kind, *_ in _GRIDS] if cases else []))


def make_figures(cases, out_dir, *, executor=None, progress=None
                 ) -> tuple[list[FigureInfo], list[str]]:
    """Draw every figure for the cases that kept their data.

    Returns the figures (ordered by kind, then case) and notes about figures that could not be
    drawn.  Raises ``ImportError`` when matplotlib is missing.  With an ``executor``
    (:mod:`dualarc.scale.executors`) the jobs run in its worker processes; ``progress`` (a
    :class:`~dualarc.progress.Phase`) is advanced once per job.
    """
    if not matplotlib_available():
        raise ImportError("matplotlib is not installed (optional extra 'plot')")
    jobs = figure_jobs(cases, out_dir)
    Path(out_dir).mkdir(parents=True, exist_ok=True)
    results = []
    if executor is None or getattr(executor, "workers", 1) <= 1:
        for job in jobs:
            results.append(_figure_job(job))
            if progress is not None:
                progress.advance()
    else:
        indexed = list(enumerate(jobs))
        got = {}
        for k, res in executor.imap_unordered(_indexed_job, indexed):
            got[k] = res
            if progress is not None:
                progress.advance()
        results = [got[k] for k in range(len(jobs))]
    figures: list[FigureInfo] = []
    notes: list[str] = []
    for f, n in results:
        figures.extend(f)
        notes.extend(n)
    order = [k for k, *_ in _PER_CASE[:3]] + ["accelerometers", "loads", "turbulence",
                                              "complementary", "dead_reckoning"]
    figures.sort(key=lambda f: order.index(f.kind) if f.kind in order else len(order))
    return figures, notes


def _indexed_job(item):
    k, job = item
    return k, _figure_job(job)
