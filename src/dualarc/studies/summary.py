"""What a study run shows, in a few numbers: the headline (the finding, the thesis's truth-fed
EKF beside the best honest estimator) and the summary of every honest estimator.

Used by the command line (the last lines of ``dualarc``, ``--json``) and by the report (its
summary table and its scorecard, :func:`scorecard`), so both say the same thing.
"""

from __future__ import annotations

import math
from typing import Any

from ..provenance import TRUTH_FED
from .reference import published_value
from .tables import FACTOR, TableData, ratio, row_match

__all__ = ["FINDING", "NOT_REPRODUCED", "REPRODUCED", "UNDER_HYPOTHESIS", "claim_text",
           "confirmed", "headline", "honest_summary", "reference_case", "scorecard"]

#: The verdicts of :func:`scorecard`.
REPRODUCED = "reproduced"
UNDER_HYPOTHESIS = f"within {FACTOR:g} under a named hypothesis"
NOT_REPRODUCED = "not reproduced"

FINDING = ("the thesis's array attitude is an identity map of the attitude fed in, so its "
           "published errors were obtained with the true attitude")

#: Estimators without attitude rows or whose rows are not an attitude estimate.
_NOT_ATTITUDE = ("dead_reckoning", "dead_reckoning_gnss")


def _value(rows, estimator: str, phase: str, turb: bool, quantity: str, statistic: str
           ) -> dict[str, Any] | None:
    for r in rows:
        if (r["estimator"] == estimator and r["phase"] == phase
                and bool(r["turbulence"]) == turb and r["quantity"] == quantity
                and r["statistic"] == statistic):
            return r
    return None


def reference_case(rows) -> tuple[str, bool] | None:
    """The case the headline quotes: Phase III in turbulence (the thesis's hardest, Table
    4.21) when the run has it, else the last phase flown, turbulent if flown so."""
    cases = {(r["phase"], bool(r["turbulence"])) for r in rows if r.get("study") == "nominal"}
    if not cases:
        cases = {(r["phase"], bool(r["turbulence"])) for r in rows}
    if not cases:
        return None
    if ("III", True) in cases:
        return ("III", True)
    order = {"I": 1, "II": 2, "III": 3}
    return max(cases, key=lambda c: (order.get(c[0], 0), c[1]))


def _fmt(x: float | None) -> str:
    if x is None or not math.isfinite(x):
        return "n/a"
    return f"{x:.2g}" if abs(x) < 0.1 else f"{x:.3g}" if abs(x) < 10 else f"{x:.0f}"


def honest_summary(rows, phase: str | None = None, turb: bool | None = None
                   ) -> list[dict[str, Any]]:
    """Per honest (not truth-fed) attitude estimator of the nominal study: pitch and roll mean
    and maximum absolute error (deg, means over the runs) in the calm and the turbulent
    ``phase`` (default: the :func:`reference_case`'s phase), and the worst maximum over every
    case.  Sorted best first (by the larger of pitch and roll mean error in turbulence)."""
    rows = [r for r in rows if r.get("study", "nominal") == "nominal"]
    ref = reference_case(rows)
    if ref is None:
        return []
    phase = phase or ref[0]
    names: list[str] = []
    for r in rows:
        if (not r["truth_fed"] and TRUTH_FED not in str(r.get("label", ""))
                and r["quantity"] == "pitch_error" and r["estimator"] not in _NOT_ATTITUDE
                and r["estimator"] not in names):
            names.append(r["estimator"])
    out = []
    for name in names:
        entry: dict[str, Any] = {"estimator": name, "phase": phase}
        for tag, t in (("calm", False), ("turbulence", True)):
            for q in ("pitch", "roll"):
                for stat in ("mean_abs", "max_abs"):
                    r = _value(rows, name, phase, t, f"{q}_error", stat)
                    entry[f"{tag}_{q}_{stat.split('_')[0]}_deg"] = None if r is None else \
                        float(r["value"])
                    if r is not None:
                        entry["label"] = r["label"]
                        entry["runs"] = int(r["runs"])
        worst = [float(r["value"]) for r in rows if r["estimator"] == name
                 and r["statistic"] == "max_abs" and r["quantity"] in ("pitch_error",
                                                                        "roll_error")]
        entry["worst_max_deg"] = max(worst) if worst else None
        out.append(entry)

    def key(e):
        vals = [e.get(f"turbulence_{q}_mean_deg") for q in ("pitch", "roll")]
        if any(v is None for v in vals):
            vals = [e.get(f"calm_{q}_mean_deg") for q in ("pitch", "roll")]
        vals = [v for v in vals if v is not None and math.isfinite(v)]
        return max(vals) if vals else math.inf

    return sorted(out, key=key)


def headline(run) -> dict[str, Any]:
    """The finding and, for the reference case, the thesis's published truth-fed EKF errors
    beside the best honest estimator of this run (deg; JSON-ready, with ``text`` lines)."""
    rows = run.rows
    out: dict[str, Any] = {"finding": FINDING}
    ref = reference_case(rows)
    if ref is None:
        return out
    phase, turb = ref
    case = f"Phase {phase}, {'turbulence' if turb else 'calm air'}"
    out["case"] = {"phase": phase, "turbulence": turb}
    fed = _value(rows, "array_signal_differencing", phase, turb, "pitch_error", "max_abs")
    cl = _value(rows, "array_sd_closed_loop", phase, turb, "pitch_error", "max_abs")
    if fed is not None and cl is not None:
        out["evidence"] = {"array_truth_fed_max_deg": fed["value"],
                           "array_closed_loop_max_deg": cl["value"]}
        out["finding"] = (f"{FINDING} (here, {case}: pitch error {fed['value']:.1e} deg fed "
                          f"the truth, {cl['value']:.3g} deg fed its own output)")
    pub = {}
    for q in ("pitch", "roll"):
        for stat in ("mean_abs", "max_abs"):
            v = published_value(study="nominal", phase=phase, turbulence=turb, estimator="ekf",
                                quantity=f"{q}_error", statistic=stat)
            pub[f"{q}_{stat.split('_')[0]}_deg"] = None if v is None else v.value
            if v is not None:
                pub["table"] = v.table
    if pub.get("table"):
        out["thesis"] = {**pub, "text": (
            f"pitch {_fmt(pub['pitch_mean_deg'])} / roll {_fmt(pub['roll_mean_deg'])} deg mean "
            f"error, max {_fmt(pub['pitch_max_deg'])} / {_fmt(pub['roll_max_deg'])} (thesis "
            f"EKF fed the true attitude, Table {pub['table']}, {case}"
            + (", on the thesis's own aircraft" if getattr(run, "plant", "builtin") != "builtin"
               else "") + ")")}
    honest = honest_summary(rows, phase)
    if honest:
        tag = "turbulence" if turb else "calm"
        b = honest[0]
        vals = {k: b.get(f"{tag}_{k}") for k in ("pitch_mean_deg", "roll_mean_deg",
                                                 "pitch_max_deg", "roll_max_deg")}
        out["best_honest"] = {"estimator": b["estimator"], "label": b.get("label", ""),
                              "runs": b.get("runs"), **vals, "text": (
            f"pitch {_fmt(vals['pitch_mean_deg'])} / roll {_fmt(vals['roll_mean_deg'])} deg "
            f"mean error, max {_fmt(vals['pitch_max_deg'])} / {_fmt(vals['roll_max_deg'])} "
            f"({b['estimator']}: {_short(b.get('label', ''), 60)}; {case}, {b.get('runs')} "
            "runs)")}
    return out


def _short(label: str, n: int = 70) -> str:
    """A label without its parenthesised details, cut at a word boundary."""
    label = str(label).split(" (", 1)[0].strip()
    if len(label) <= n:
        return label
    return label[: n - 3].rsplit(" ", 1)[0].rstrip(",;:") + "..."


def _table_numbers(table_id: str) -> tuple[float, float] | None:
    """The range of thesis table numbers an id covers: ``4.8`` -> (4.8, 4.8), ``4.37-4.42``
    -> (4.37, 4.42) (compared as chapter and table number); ``None`` for other ids."""
    parts = str(table_id).split(" ", 1)[0].split("-")
    try:
        nums = [tuple(int(x) for x in p.split(".")) for p in parts]
    except ValueError:
        return None
    if not nums or any(len(n) != 2 for n in nums):
        return None
    return nums[0], nums[-1]  # type: ignore[return-value]


def _covered_entries(table_id: str, found: dict[str, dict[str, Any]]) -> list[str]:
    """The keys of ``found`` (as-published search results by table) that ``table_id``
    covers: itself, or each table of a range such as ``4.37-4.42``."""
    if table_id in found:
        return [table_id]
    span = _table_numbers(table_id)
    if span is None:
        return []
    out = []
    for k in found:
        n = _table_numbers(k)
        if n is not None and n[0] == n[1] and span[0] <= n[0] <= span[1]:
            out.append(k)
    return sorted(out, key=lambda k: _table_numbers(k) or (0, 0))


def _row_key(r: dict[str, Any]) -> tuple:
    """What makes a row the same row in two tables: its keys and both values (Table 4.28
    has the keys of 4.8, from another study)."""
    return (str(r.get("phase")), str(r.get("turbulence")), str(r.get("estimator")),
            str(r.get("quantity")), str(r.get("statistic")), repr(r.get("thesis")),
            repr(r.get("ours")))


def confirmed(entry: dict[str, Any]) -> bool:
    """Whether a stored as-published table (:func:`~.as_published.load_found`'s entry) is
    within 1.5 in the search and again out of sample (its ``confirmation``, on runs the
    search never drew)."""
    conf = entry.get("confirmation") or {}
    return bool(entry.get("within_1_5")) and bool(conf.get("within_1_5"))


def _switches(entry: dict[str, Any]) -> int:
    h = entry.get("hypotheses")
    if hasattr(h, "changes"):
        return len(h.changes())
    if isinstance(h, dict):
        return len(h)
    text = str(entry.get("configuration", ""))
    return 0 if not text or text.startswith("corrected") else text.count(",") + 1


def claim_text(entry: dict[str, Any]) -> str:
    """What a stored as-published table's "within 1.5" rests on, in one sentence part: its
    configuration, how many switches from how many configurations searched, the rows
    compared, the search's worst factor and the out-of-sample one."""
    search = entry.get("search") or {}
    conf = entry.get("confirmation") or {}
    n = _switches(entry)
    text = (f"{entry.get('configuration')} ({n} switch{'es' if n != 1 else ''} chosen from "
            f"{entry.get('configurations_tried', '?')} configurations searched, "
            f"{entry.get('rows_compared', '?')} rows compared; worst factor "
            f"{float(entry.get('max_ratio', math.nan)):.3g} in the search, "
            f"{search.get('runs', '?')} runs, seed {search.get('seed', '?')}")
    if not conf:
        return text + "; not confirmed out of sample)"
    return text + (f"; {float(conf.get('max_ratio', math.nan)):.3g} out of sample, "
                   f"{conf.get('runs', '?')} runs on the seed stream "
                   f"'{conf.get('seed_stream', '?')}' the search never drew)")


def scorecard(tables: list[TableData], found: dict[str, dict[str, Any]] | None = None
              ) -> list[dict[str, Any]]:
    """One entry per thesis table of ``tables`` that compares rows (a thesis value and ours):
    how many rows, how many agree (:func:`~.tables.row_match`: within a factor 1.5, or both
    at round-off), the worst row's ours / thesis (the farthest from 1; ``None`` when every
    compared row is at round-off) and the verdict.

    ``verdict``: :data:`REPRODUCED` when every compared row agrees (Tables 4.3/4.4: at
    round-off, as the README says); else :data:`UNDER_HYPOTHESIS` when the as-published
    search (``found``: :func:`~.as_published.load_found`'s entries, with ``within_1_5``,
    ``max_ratio``, ``configuration`` and ``confirmation``) brought every row of the table
    (each table of a range) within 1.5 under one configuration and its out-of-sample
    confirmation did too (:func:`confirmed`), named in ``hypothesis`` with what it rests on
    (:func:`claim_text`); else :data:`NOT_REPRODUCED` (``hypothesis_note`` names the tables
    of a range confirmed within 1.5 on their own, and those within 1.5 in the search only:
    not reproduced out of sample).  A table whose every compared row repeats a row of an
    earlier one (Tables 4.5/4.6: the rows of 4.1-4.4 side by side) is not scored: its entry
    has ``verdict`` ``None`` and ``repeats``, the tables it repeats."""
    found = found or {}
    out = []
    seen: dict[tuple, str] = {}  # the key of each compared row: the first table with it
    for t in tables:
        if getattr(t, "kind", "thesis") != "thesis" or not any(r.get("runs") for r in t.rows):
            continue
        matches = [(r, row_match(r.get("ours"), r.get("thesis"))) for r in t.rows]
        compared = [(r, m) for r, m in matches if m is not None]
        if not compared:
            continue
        keys_of = [_row_key(r) for r, _ in compared]
        if all(k in seen for k in keys_of):  # Tables 4.5/4.6 repeat the rows of 4.1-4.4
            out.append({"table": str(t.table), "title": t.title, "rows": len(compared),
                        "verdict": None,
                        "repeats": sorted({seen[k] for k in keys_of},
                                          key=lambda x: _table_numbers(x) or (0, 0))})
            continue
        for k in keys_of:
            seen.setdefault(k, str(t.table))
        agree = [m for _, m in compared if m in ("within", "round-off")]
        rated = [ratio(r.get("ours"), r.get("thesis")) for r, m in compared if m != "round-off"]
        worst = max(rated, key=lambda q: abs(math.log(q)) if q > 0 else math.inf,
                    default=None)
        entry: dict[str, Any] = {
            "table": str(t.table), "title": t.title, "rows": len(compared),
            "agree": len(agree), "round_off": sum(m == "round-off" for _, m in compared),
            "worst_ratio": worst, "verdict": NOT_REPRODUCED, "hypothesis": None,
            "hypothesis_max_ratio": None, "hypothesis_note": None}
        _verdict(entry, _covered_entries(str(t.table), found), found,
                  len(agree) == len(compared))
        out.append(entry)
    return out


def _verdict(entry: dict[str, Any], keys: list[str], found: dict[str, dict[str, Any]],
             all_agree: bool) -> None:
    """Fill a scorecard entry's verdict and hypothesis fields (see :func:`scorecard`)."""
    named = [k for k in keys if confirmed(found[k])]
    in_sample = [k for k in keys if found[k].get("within_1_5") and k not in named]
    if all_agree:
        entry["verdict"] = REPRODUCED
    elif named and len(named) == len(keys):
        entry["verdict"] = UNDER_HYPOTHESIS
        entry["hypothesis"] = "; ".join(
            (f"Table {k}: " if len(keys) > 1 else "") + claim_text(found[k]) for k in named)
        entry["hypothesis_max_ratio"] = max(
            float(found[k]["confirmation"].get("max_ratio", math.nan)) for k in named)
        return
    notes = [f"Table {k} alone within {FACTOR:g} under {claim_text(found[k])}"
             for k in named if len(keys) > 1]
    notes += [f"Table {k} within {FACTOR:g} in the search only, not reproduced on a fresh "
              f"seed: {claim_text(found[k])}" for k in in_sample]
    if notes and not all_agree:
        entry["hypothesis_note"] = "; ".join(notes)
