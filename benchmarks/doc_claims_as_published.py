"""More claims of ``benchmarks/refresh_docs.py``: the figures of docs/study.md's experiments on
Chapter 4 as the thesis ran it, each re-measured with the functions ``dualarc study
--as-published`` runs (:mod:`dualarc.studies.as_published`, :mod:`dualarc.studies.
published_search`), not read from its printed report.

Two measurements (:data:`MEASURES`):

* ``ap_switches`` (seconds; in the default pass): one switch of ``ThesisHypotheses``
  against the corrected default on the nominal cases of the tables it concerns, 5 runs per
  case, seed 0, seed stream ``confirmation``: the runs on which ``dualarc study
  --as-published`` tries every configuration of a table's grid (its envelopes), so for a
  table that misses the factor 1.5 these are that run's rows for these two configurations.
  No command prints one configuration's rows of the grid (the envelope prints the range over
  all of them), hence the direct run (:func:`~dualarc.studies.published_search.table_cases`,
  :func:`~dualarc.studies.feasibility.run_case`).
* ``ap_run`` (long: ``--long``): ``dualarc study --as-published`` in full
  (:func:`~dualarc.studies.as_published.run_as_published` at 20 runs, seed 0, the stored
  configurations), whose figures are its 20-run rows and, for every table that misses the
  factor 1.5, the envelope, coverage and turbulent / calm ratios over the table's grid at 5
  runs.  No stored artifact holds them (``as_published.json`` stores each table's largest
  factor only, claimed elsewhere), so the claims re-run it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from typing import Any

from doc_registry import Claim

__all__ = ["CLAIMS", "MEASURES"]

_NOMINAL_EKF = {"4.8": ("I", "calm"), "4.9": ("I", "turb"), "4.14": ("II", "calm"),
                "4.15": ("II", "turb"), "4.20": ("III", "calm"), "4.21": ("III", "turb")}


def _max_rows(rows: Iterable[dict[str, Any]], estimator: str) -> dict[str, float]:
    """``{quantity: value}`` of an estimator's ``max_abs`` rows (the study's rows)."""
    return {r["quantity"]: r["value"] for r in rows
            if r["estimator"] == estimator and r["statistic"] == "max_abs"}


def _switches() -> dict[str, float]:
    """One switch against the corrected default (5 runs, seed 0, stream ``confirmation``):
    ``reference_delay=1`` on the EKF's nominal cases (Tables 4.8-4.21: pitch and roll maxima,
    deg, keyed ``default|delay/<phase>/<calm|turb>/<pitch|roll>``), the signal-differencing
    array's Phase I pitch maximum under it (``step/I``: the largest pitch change in one step,
    which it returns exactly), and ``rate_gyro_printed=True`` on Table 4.1's cases
    (``rate_gyro/default|printed/<phase>/<calm|turb>``, pitch maxima, deg)."""
    from dataclasses import replace

    from dualarc.studies import published_search as PS
    from dualarc.studies.feasibility import CONFIRMATION_STREAM, StudyConfig, run_case
    from dualarc.studies.hypotheses import DEFAULT

    base = StudyConfig(runs=5, seed=0, seed_stream=CONFIRMATION_STREAM)
    delay = replace(DEFAULT, reference_delay=1)
    out: dict[str, float] = {}
    for name, hyp in (("default", DEFAULT), ("delay", delay)):
        for table, (phase, turb) in _NOMINAL_EKF.items():
            (case,) = PS.table_cases(table, hyp, base)
            got = _max_rows(run_case(case).rows, "ekf")
            for axis in ("pitch", "roll"):
                out[f"{name}/{phase}/{turb}/{axis}"] = got[f"{axis}_error"]
    (case,) = PS.table_cases("4.8", delay, base)
    sd = replace(case, estimators=("array_signal_differencing",))
    out["step/I"] = _max_rows(run_case(sd).rows, "array_signal_differencing")["pitch_error"]
    for name, hyp in (("default", DEFAULT), ("printed", replace(DEFAULT,
                                                                  rate_gyro_printed=True))):
        for case in PS.table_cases("4.1", hyp, base):
            phase = {"phase1": "I", "phase2": "II", "phase3": "III"}[case.scenario]
            key = f"rate_gyro/{name}/{phase}/{'turb' if case.turbulence else 'calm'}"
            out[key] = _max_rows(run_case(case).rows, "array_rate_based")["pitch_error"]
    _switch_ranges(out)
    return out


def _switch_ranges(out: dict[str, float]) -> None:
    """The range docs/study.md quotes: the pitch maxima of Phases I and III (calm and
    turbulent) per configuration."""
    for name in ("default", "delay"):
        pitch = [out[f"{name}/{p}/{t}/pitch"] for p in ("I", "III") for t in ("calm", "turb")]
        out[f"{name}/pitch_I_III_min"], out[f"{name}/pitch_I_III_max"] = min(pitch), max(pitch)


# --------------------------------------------------------------------------- the full run
def _rows_of(rows: Iterable[dict[str, Any]], **where: Any) -> list[dict[str, Any]]:
    """The rows whose fields equal ``where`` (``quantity`` may be a tuple of names)."""
    def hit(r: dict[str, Any]) -> bool:
        for k, v in where.items():
            if isinstance(v, tuple) and r[k] not in v:
                return False
            if not isinstance(v, tuple) and r[k] != v:
                return False
        return True
    return [r for r in rows if hit(r)]


def _span(out: dict[str, float], key: str, values: Iterable[float]) -> None:
    """``key/min`` and ``key/max`` of ``values`` (none: a clear error)."""
    values = [float(v) for v in values]
    if not values:
        raise ValueError(f"no rows for {key!r}: the as-published run's rows changed")
    out[f"{key}/min"], out[f"{key}/max"] = min(values), max(values)


def _run_rows(run: Any, out: dict[str, float]) -> None:
    """The 20-run rows: Tables 4.1/4.2 (ratios of means and maxima, the max / mean shape),
    4.41's pitch maximum and its spread, 4.43's turbulent maxima against the air-relative
    path, the Euler-axes bias maxima of Tables 4.15, 4.20, 4.21."""
    from dualarc.studies.as_published import shape_rows

    match = {m.table: m for m in run.matches}
    rg = [r for t in ("4.1", "4.2") for r in match[t].rows]
    _span(out, "rate_gyro/mean_ratio", (r["ratio"] for r in rg if r["statistic"] == "mean_abs"))
    _span(out, "rate_gyro/max_ratio", (r["ratio"] for r in rg if r["statistic"] == "max_abs"))
    _span(out, "rate_gyro/ours_max_mean",
          (s["ours_max_mean"] for t in ("4.1", "4.2") for s in shape_rows(match[t])))
    (cf,) = _rows_of(match["4.41"].rows, quantity="pitch_error", statistic="max_abs")
    out["cf_4.41/pitch_max"], out["cf_4.41/pitch_max_spread"] = cf["ours"], cf["spread"]
    dr = _rows_of(match["4.43"].rows, turbulence=True, statistic="max_abs")
    _span(out, "dr_4.43/turb_max", (r["ours"] for r in dr))
    _span(out, "dr_4.43/turb_max_ratio", (r["ratio"] for r in dr))
    bias: list[float] = []
    for t in ("4.15", "4.20", "4.21"):
        if match[t].hypotheses.ekf_model != "euler-axes":
            raise ValueError(f"Table {t}'s stored configuration is no longer the Euler-axes "
                             f"filter ({match[t].configuration}): the claim's premise changed")
        bias += [r["ours"] for r in match[t].rows if r["quantity"].endswith("_rate_bias_error")
                 and r["statistic"] == "max_abs" and r["thesis"] > 1.0]
    _span(out, "euler_axes/bias_max", bias)
    for axis, q in (("pitch", "q"), ("roll", "p")):
        (r,) = _rows_of(match["4.20"].rows, quantity=f"{axis}_rate_bias_error",
                        statistic="max_abs")
        out[f"euler_axes/4.20/{q}"] = r["ours"]


def _bias_of(study: str) -> float:
    """The true gyro bias (deg/s) of a study of the reference file: a sensitivity cell's, or
    the nominal study's (:class:`~dualarc.studies.feasibility.StudyConfig`'s)."""
    from dualarc.studies.feasibility import StudyConfig
    from dualarc.studies.published_search import study_case

    return study_case(study, StudyConfig())[1]


def _envelopes(run: Any, out: dict[str, float]) -> None:
    """The 5-run envelopes of the sensitivity tables (every configuration of the grid): Table
    4.16's Phase II pitch-bias maxima at a bias of 0.2 deg/s (the range of every value tried),
    4.23's turbulent roll-bias maxima at 0.2 and 1 deg/s (the largest), 4.11's calm roll maxima
    at 1-10 deg/s (per row the smallest value tried; their range)."""
    env = run.envelopes
    rows = [r for r in _rows_of(env["4.16"], quantity="pitch_rate_bias_error",
                                statistic="max_abs") if _bias_of(r["study"]) == 0.2]
    _span(out, "env_4.16/pitch_bias_max_b0.2",
          [r["tried_min"] for r in rows] + [r["tried_max"] for r in rows])
    rows = [r for r in _rows_of(env["4.23"], quantity="roll_rate_bias_error",
                                statistic="max_abs", turbulence=True)
            if _bias_of(r["study"]) in (0.2, 1.0)]
    _span(out, "env_4.23/turb_roll_bias_max_b0.2_1", (r["tried_max"] for r in rows))
    rows = [r for r in _rows_of(env["4.11"], quantity="roll_error", statistic="max_abs",
                                turbulence=False) if _bias_of(r["study"]) >= 1.0]
    _span(out, "env_4.11/calm_roll_max_b1_10_tried_min", (r["tried_min"] for r in rows))


def _coverage_4_10(run: Any, out: dict[str, float]) -> None:
    """Table 4.10's coverage over its grid (5 runs): the most rows one configuration brings
    within 1.5 (``joint``) of the rows compared, the rows no configuration reaches, and of the
    rows that configuration leaves, how many are turbulent mean bias errors."""
    res = run.searches["4.10"]
    cov = res.coverage
    out["cov_4.10/joint"], out["cov_4.10/rows"] = cov["joint"], cov["rows"]
    out["cov_4.10/unreachable"] = cov["unreachable"]
    best = next(m for m in res.ranking if m.configuration == cov["joint_configuration"])
    left = [r for r in best.rows if r["thesis"] > 0 and not (
        math.isfinite(r["ours"]) and r["ours"] > 0
        and abs(math.log(r["ours"] / r["thesis"])) <= math.log(1.5))]
    out["cov_4.10/left"] = len(left)
    out["cov_4.10/left_turb_mean_bias"] = sum(
        r["turbulence"] and r["statistic"] == "mean_abs"
        and r["quantity"].endswith("_rate_bias_error") for r in left)
    out["cov_4.10/joint_is_delay_euler_bias0.1"] = float(
        best.hypotheses.reference_delay == 1 and best.hypotheses.ekf_model == "euler-axes"
        and best.hypotheses.ekf_bias_initial_deg_s == 0.1)


def _turbulence(run: Any, out: dict[str, float]) -> None:
    """The turbulent / calm ratios of the mean bias errors that no tried configuration comes
    within 1.5 of (5 runs): Table 4.10 (pitch), 4.17 (roll), 4.22 (pitch); per table the range
    of the thesis's ratios and the range over every tried configuration's (the smallest and
    the largest of those rows), and how many rows."""
    for table in ("4.10", "4.17", "4.22"):
        rows = [r for r in run.searches[table].turbulence if not r["reached"]
                and r["statistic"] == "mean_abs" and r["quantity"].endswith("_rate_bias_error")]
        _span(out, f"turb_{table}/thesis", (r["thesis_ratio"] for r in rows))
        _span(out, f"turb_{table}/tried",
              [r["tried_min"] for r in rows] + [r["tried_max"] for r in rows])
        out[f"turb_{table}/rows"] = len(rows)


def _as_published_run() -> dict[str, float]:
    """``dualarc study --as-published`` in full (20 runs, seed 0, seed stream
    ``confirmation``, the stored configurations; the envelopes at 5 runs), one process, timed
    (``wall_s``); see the module doc."""
    import time

    from dualarc.studies.as_published import run_as_published
    from dualarc.studies.feasibility import StudyConfig

    t0 = time.perf_counter()
    run = run_as_published(StudyConfig(runs=20, seed=0))
    out: dict[str, float] = {"wall_min": (time.perf_counter() - t0) / 60.0}
    _run_rows(run, out)
    _envelopes(run, out)
    _coverage_4_10(run, out)
    _turbulence(run, out)
    bad = sorted(k for k, v in out.items() if not math.isfinite(v))
    if bad:
        raise ValueError(f"non-finite figures of the as-published run: {bad}")
    return out


MEASURES: dict[str, Callable[[], dict[str, Any]]] = {
    "ap_switches": _switches, "ap_run": _as_published_run,
}


def _claims(rows: Iterable[tuple[str, str, str, str]], **kw: Any) -> list[Claim]:
    """``Claim("study_ap_<name>", docs/study.md, pattern, measure, key)`` per row."""
    return [Claim(f"study_ap_{name}", "docs/study.md", rx, measure, key, **kw)
            for name, measure, key, rx in rows]


_S, _R = "ap_switches", "ap_run"
_N = r"([\d.]*\d)"  # the claimed number: the pattern's first group

#: "Why the numbers differ" and "The unit delay is the thesis's EKF pattern": one switch
#: against the corrected default (5 runs; cheap, in the default pass)
_SWITCH_CLAIMS = _claims((
    ("delay_phase1_pitch", _S, "delay/I/calm/pitch",
     rf"Phase I pitch error, {_N} deg against the published 0\.206"),
    ("step_phase1", _S, "step/I", rf"in one 0\.01 s step \({_N} deg\)"),
    ("delay_phase1_roll", _S, "delay/I/calm/roll",
     rf"with the roll error at the noise \({_N} vs 0\.013 deg\)"),
    ("printed_phase3", _S, "rate_gyro/printed/III/calm", rf"\(calm, 5 runs: max {_N} vs"),
    ("printed_default_phase3", _S, "rate_gyro/default/III/calm",
     rf"\(calm, 5 runs: max [\d.]+ vs {_N} deg;"),
    ("printed_phase2", _S, "rate_gyro/printed/II/calm", rf"deg; Phase II {_N} vs [\d.]+\)"),
    ("printed_default_phase2", _S, "rate_gyro/default/II/calm",
     rf"deg; Phase II [\d.]+ vs {_N}\)"),
    ("delay_default_pitch_min", _S, "default/pitch_I_III_min",
     rf"pitch maxima of Phases I and III from {_N} to"),
    ("delay_default_pitch_max", _S, "default/pitch_I_III_max",
     rf"pitch maxima of Phases I and III from {_N} to"),
    ("delay_pitch_min", _S, "delay/pitch_I_III_min",
     rf"Phases I and III from [\d.]+ to {_N}-[\d.]+ deg"),
    ("delay_pitch_max", _S, "delay/pitch_I_III_max",
     rf"Phases I and III from [\d.]+ to [\d.]+-{_N} deg"),
    ("delay_phase3_roll_calm", _S, "delay/III/calm/roll",
     rf"the Phase III roll maxima to {_N}/[\d.]+ deg"),
    ("delay_phase3_roll_turb", _S, "delay/III/turb/roll",
     rf"the Phase III roll maxima to [\d.]+/{_N} deg"),
    ("delay_phase1_roll_5", _S, "delay/I/calm/roll", rf"\(Phase I roll {_N} vs 0\.013 deg"),
    ("delay_phase2_pitch_calm", _S, "delay/II/calm/pitch", rf"Phase II pitch {_N}/[\d.]+ vs"),
    ("delay_phase2_pitch_turb", _S, "delay/II/turb/pitch", rf"Phase II pitch [\d.]+/{_N} vs"),
    ("delay_phase2_roll_calm", _S, "delay/II/calm/roll",
     rf"^\s*{_N}/[\d.]+ deg \(published 0\.41/0\.46\)"),
    ("delay_phase2_roll_turb", _S, "delay/II/turb/roll",
     rf"^\s*[\d.]+/{_N} deg \(published 0\.41/0\.46\)"),
    ("delay_phase1_turb_roll", _S, "delay/I/turb/roll",
     rf"the Phase I turbulent roll maximum at {_N} deg"),
))

#: the figures of ``dualarc study --as-published`` in full (long: ``--long``)
_RUN_CLAIMS = _claims((
    ("rate_gyro_mean_min", _R, "rate_gyro/mean_ratio/min", rf"means \(ratios {_N}-"),
    ("rate_gyro_mean_max", _R, "rate_gyro/mean_ratio/max",
     rf"means \(ratios [\d.]+-{_N} at 20 runs\)"),
    ("rate_gyro_max_min", _R, "rate_gyro/max_ratio/min", rf"but maxima {_N}-[\d.]+ times"),
    ("rate_gyro_max_max", _R, "rate_gyro/max_ratio/max", rf"but maxima [\d.]+-{_N} times"),
    ("rate_gyro_shape_min", _R, "rate_gyro/ours_max_mean/min",
     rf"uniform error's ratio is 2\), ours {_N}-"),
    ("rate_gyro_shape_max", _R, "rate_gyro/ours_max_mean/max",
     rf"uniform error's ratio is 2\), ours [\d.]+-{_N}"),
    ("euler_axes_bias_min", _R, "euler_axes/bias_max/min",
     rf"of Eq 2\.22, brings them to {_N}-"),
    ("euler_axes_bias_max", _R, "euler_axes/bias_max/max",
     rf"of Eq 2\.22, brings them to [\d.]+-{_N} deg/s"),
    ("euler_axes_4.20_q", _R, "euler_axes/4.20/q", rf"\(Table 4\.20 at 20 runs: q {_N} vs"),
    ("euler_axes_4.20_p", _R, "euler_axes/4.20/p", rf"q [\d.]+ vs 1\.92, p {_N} vs"),
    ("env_4.16_min", _R, "env_4.16/pitch_bias_max_b0.2/min",
     rf"every tried configuration's \({_N}-[\d.]+ deg/s\)"),
    ("env_4.16_max", _R, "env_4.16/pitch_bias_max_b0.2/max",
     rf"every tried configuration's \([\d.]+-{_N} deg/s\)"),
    ("env_4.23_max", _R, "env_4.23/turb_roll_bias_max_b0.2_1/max",
     rf"above every tried configuration's \(at most {_N}\)"),
    ("cov_4.10_joint", _R, "cov_4.10/joint", rf"Table 4\.10 has {_N} of its"),
    ("cov_4.10_rows", _R, "cov_4.10/rows", rf"Table 4\.10 has \d+ of its {_N} rows"),
    ("cov_4.10_left_turb", _R, "cov_4.10/left_turb_mean_bias",
     rf"configuration; {_N} of the \d+ rows left are the"),
    ("cov_4.10_left", _R, "cov_4.10/left", rf"configuration; \d+ of the {_N} rows left are the"),
    ("turb_4.10_thesis_min", _R, "turb_4.10/thesis/min",
     rf"turbulent / calm mean bias error {_N}-"),
    ("turb_4.10_thesis_max", _R, "turb_4.10/thesis/max",
     rf"turbulent / calm mean bias error [\d.]+-{_N}\)"),
    ("turb_4.10_tried_min", _R, "turb_4.10/tried/min",
     rf"where every tried configuration gives {_N}-"),
    ("turb_4.10_tried_max", _R, "turb_4.10/tried/max",
     rf"where every tried configuration gives [\d.]+-{_N}:"),
    ("turb_4.17_thesis_min", _R, "turb_4.17/thesis/min", rf"4\.17 roll bias: thesis {_N}-"),
    ("turb_4.17_thesis_max", _R, "turb_4.17/thesis/max",
     rf"4\.17 roll bias: thesis [\d.]+-{_N},"),
    ("turb_4.17_tried_min", _R, "turb_4.17/tried/min",
     rf"4\.17 roll bias: thesis [\d.]+-[\d.]+, tried\s+{_N}-"),
    ("turb_4.17_tried_max", _R, "turb_4.17/tried/max",
     rf"4\.17 roll bias: thesis [\d.]+-[\d.]+, tried\s+[\d.]+-{_N}\)"),
    ("turb_4.22_thesis", _R, "turb_4.22/thesis/max", rf"4\.22 pitch bias: {_N}, tried"),
    ("turb_4.22_tried_min", _R, "turb_4.22/tried/min", rf"4\.22 pitch bias: [\d.]+, tried {_N}-"),
    ("turb_4.22_tried_max", _R, "turb_4.22/tried/max",
     rf"4\.22 pitch bias: [\d.]+, tried [\d.]+-{_N}\)"),
    ("env_4.11_min", _R, "env_4.11/calm_roll_max_b1_10_tried_min/min",
     rf"^\s*\({_N}-[\d.]+ deg at the same biases\)"),
    ("env_4.11_max", _R, "env_4.11/calm_roll_max_b1_10_tried_min/max",
     rf"^\s*\([\d.]+-{_N} deg at the same biases\)"),
    ("cf_4.41_spread", _R, "cf_4.41/pitch_max_spread",
     rf"Table 4\.41's pitch maximum is {_N} deg on a mean"),
    ("cf_4.41_mean", _R, "cf_4.41/pitch_max", rf"pitch maximum is [\d.]+ deg on a mean of {_N}\)"),
    ("dr_4.43_min", _R, "dr_4.43/turb_max/min", rf"they come out at {_N}-[\d.]+ ft maxima"),
    ("dr_4.43_max", _R, "dr_4.43/turb_max/max", rf"they come out at [\d.]+-{_N} ft maxima"),
    ("dr_4.43_factor_min", _R, "dr_4.43/turb_max_ratio/min",
     rf"ft maxima \(factors\s+{_N}-[\d.]+ at 20 runs"),
    ("dr_4.43_factor_max", _R, "dr_4.43/turb_max_ratio/max",
     rf"ft maxima \(factors\s+[\d.]+-{_N} at 20 runs"),
), long=True)

#: the run's time over several runs on the shared machine: a range, each end a bound
_TIME = r"minutes over three runs on the 2-core\s+KVM guest"
_TIME_CLAIMS = [
    *_claims((("run_minutes_low", _R, "wall_min", rf"the run {_N}-\d+ {_TIME}"),),
             long=True, tolerance=0.5, bound="low"),
    *_claims((("run_minutes_high", _R, "wall_min", rf"the run \d+-{_N} {_TIME}"),),
             long=True, tolerance=0.5, bound="high")]

CLAIMS: list[Claim] = [*_SWITCH_CLAIMS, *_RUN_CLAIMS, *_TIME_CLAIMS]
