"""The sections of the report, in order, as document blocks (:mod:`dualarc.report.document`).

:func:`build_document` puts them together: the title (with the QUICK and plant warnings),
the scorecard (every compared thesis table, its verdict and worst ratio), the contents, the
finding box, the summary of the honest estimators, why the numbers differ
from the thesis, the array as a rate sensor (given as markdown, :func:`markdown_blocks`), how
to read the tables, the thesis tables, all estimators side by side, further metrics, the
figures, the configuration (seeds, environment, timings) and the notes.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .. import __version__
from ..studies.summary import NOT_REPRODUCED, REPRODUCED, UNDER_HYPOTHESIS, scorecard
from .document import (
    NOT_TRUTH_FED,
    STAT_SHORT,
    TRUTH_FED,
    Cell,
    Inline,
    SectionFigure,
    Table,
    fed_cell,
    format_number,
    num_cell,
    ratio_cell,
    slug,
    yes_no,
)
from .table_views import (
    further_tables,
    is_comparison,
    kv_table,
    legend_table,
    long_table,
    pivot_tables,
    table_heading,
)

if TYPE_CHECKING:
    from ..studies.feasibility import CaseResult
    from ..studies.study import StudyRun
    from .figures import FigureInfo

__all__ = ["build_document", "case_seed_sequence", "markdown_blocks", "reproduce_snippet"]

_RUNNERS = {"study": "run_nominal", "nominal": "run_nominal", "sensitivity": "run_sensitivity",
            "sensors": "run_sensor_studies", "extended": "run_extended"}

#: The finding box's heading (its entry in the contents is shorter).
_FINDING = "Finding: the array attitude returns the reference attitude it is given"


def build_document(run: StudyRun, table_files: dict[int, str], figures: Sequence[FigureInfo],
                   figure_note: str | None, generated: str,
                   array_blocks: Sequence[tuple] = ()) -> list[tuple]:
    """Every block of the report of ``run``: ``table_files`` maps the index of each table of
    ``run.tables`` to its CSV stem; ``figures`` (with their ``notes`` of failed figures),
    ``figure_note`` (why figures were skipped, or ``None``); ``generated``: the UTC time;
    ``array_blocks``: the section "the array as a rate sensor" (or none)."""
    thesis_header = _thesis_header(run)
    summary = _summary_table(run, thesis_header)
    blocks = _title(run, generated)
    blocks += _scorecard(run)
    blocks += _contents(summary is not None, bool(array_blocks))
    blocks += _finding(run)
    blocks += _summary(summary)
    blocks += _differences(run, thesis_header)
    blocks += list(array_blocks)
    blocks += _reading(run)
    blocks += _thesis_tables(run, table_files, thesis_header)
    blocks += _comparison(run, table_files)
    blocks += _further(run)
    blocks += _figures(figures, figure_note)
    blocks += _configuration(run, generated)
    blocks += _notes(run, figures, figure_note)
    return blocks


# --------------------------------------------------------------------------- the run


def _runs_text(run: StudyRun) -> str:
    n_runs = sorted({int(r["runs"]) for r in run.rows if r.get("runs")})
    return ", ".join(str(n) for n in n_runs) or "?"


def _plant(run: StudyRun) -> str:
    return getattr(run, "plant", "builtin")


def _thesis_header(run: StudyRun) -> str:
    return "Thesis (its aircraft)" if _plant(run) == "jsbsim" else "Thesis"


def case_seed_sequence(case: CaseResult) -> list[int] | None:
    """The seed sequence a case draws from (``None`` when its configuration has none)."""
    try:
        return [int(v) for v in case.config.seed_sequence()]
    except (AttributeError, TypeError, ValueError):
        return None


def reproduce_snippet(run: StudyRun) -> str:
    """Python code that runs the study again from the report's ``config.json``."""
    runner = _RUNNERS.get(run.name, "run_nominal")
    quick = any("QUICK" in str(n) for n in run.notes)
    return (
        "import json\n"
        "from dualarc.studies.feasibility import StudyConfig\n"
        f"from dualarc.studies.study import {runner}\n"
        "from dualarc.report.render import write_report\n\n"
        'cfg = json.load(open("config.json"))["config"]\n'
        "cfg = StudyConfig(**{k: tuple(v) if isinstance(v, list) else v "
        "for k, v in cfg.items()})\n"
        f"run = {runner}(cfg{', quick=True' if quick else ''})\n"
        'write_report(run, "report-again")\n'
    )


# --------------------------------------------------------------------------- title, contents


def _title(run: StudyRun, generated: str) -> list[tuple]:
    """The title, the run in one line, the QUICK and plant warnings and the files."""
    runs_text = _runs_text(run)
    blocks: list[tuple] = [("h", 1, run.title, "top")]
    blocks.append(("p", [f"dualarc {__version__} · study '{run.name}' · {len(run.cases)} "
                         f"case(s) · {runs_text} Monte Carlo run(s) per case · generated "
                         f"{generated} (UTC)"]))
    quick = bool(getattr(run, "quick", False)) or any("QUICK" in str(n) for n in run.notes)
    if quick:
        blocks.append(("box", "quick", "QUICK run: a smoke test, not for conclusions", [[
            f"This report comes from a quick run ({runs_text} Monte Carlo run(s) per case, "
            "reduced grids): the means below are too uncertain to conclude from and the "
            "spreads rest on too few runs. Run ", ("code", "dualarc"), " (the full study, 20 "
            "runs per case) for numbers to quote."]], "warn"))
    if _plant(run) == "jsbsim":
        blocks.append(("box", "plant", "Plant: JSBSim's f16, not the thesis's aircraft", [[
            "The truth in this report was flown by JSBSim's f16 model (its own aerodynamics, "
            "control system and turbulence) through the thesis's manoeuvres, not by the "
            "thesis's aircraft. The Thesis column is the value the thesis published for its "
            "own aircraft: the comparison shows whether the conclusions carry over to another "
            "plant, not a reproduction. The truth-fed rows stay at round-off on any plant (the "
            "array returns the attitude fed in whatever the aircraft)."]], "warn"))
    blocks.append(("p", ["Files: ", ("a", "report.md", "report.md"), " · ",
                         ("a", "config.json", "config.json"), " · ",
                         ("a", "tables/metrics.csv", "tables/metrics.csv"),
                         " (every tidy metric row) · one CSV per table (linked under each)."]))
    return blocks


def _contents(has_summary: bool, has_array_rates: bool) -> list[tuple]:
    """The list of links to the sections."""
    contents = [("scorecard", "Scorecard: every compared thesis table"),
                ("statement", "Finding: the array attitude returns the reference it is given")]
    if has_summary:
        contents.append(("summary", "Summary: what each honest estimator achieves"))
    contents.append(("differences", "Why the numbers differ from the thesis"))
    if has_array_rates:
        contents.append(("array-rates", "The array as a rate sensor"))
    contents += [("reading", "How to read the tables"), ("thesis-tables", "Thesis tables"),
                 ("comparison", "All estimators side by side"),
                 ("further", "Further metrics"), ("figures", "Figures"),
                 ("configuration", "Configuration, seeds, environment and timings"),
                 ("notes", "Notes")]
    return [("ul", [[("a", t, f"#{a}")] for a, t in contents])]


# --------------------------------------------------------------------------- the finding


def _finding(run: StudyRun) -> list[tuple]:
    """The finding box: the statement (once), then the published tables it concerns."""
    paras: list[list[Inline]] = [[run.statement]]
    paras.append([("b", "Published tables computed this way: "), "the array 4.1-4.6, the EKF "
                  "4.8-4.36, the complementary filter 4.37-4.42 and dead reckoning 4.43."])
    return [("box", "statement", _FINDING, paras)]


# --------------------------------------------------------------------------- the scorecard


_VERDICT_CLS = {REPRODUCED: "v-reproduced", UNDER_HYPOTHESIS: "v-hypothesis",
                NOT_REPRODUCED: "v-not"}


def _scorecard_table(entries: list[dict[str, Any]], thesis_tables: dict[str, str]) -> Table:
    header = ["Table", "Title", "Verdict", "Rows within 1.5", "Worst ours / thesis",
              "Under the named hypothesis (as-published search)"]
    rows = []
    for e in entries:
        if e["worst_ratio"] is None:
            worst = Cell("round-off", "num", "every compared row at round-off on both sides")
        else:  # the ratio against 1: its badge says within or outside 1.5
            worst = ratio_cell(e["worst_ratio"], 1.0)
        agree = f"{e['agree']} of {e['rows']}"
        if e["round_off"]:
            agree += f" ({e['round_off']} at round-off)"
        if e["hypothesis"]:
            hyp = f"{e['hypothesis']}; dualarc study --as-published"
        else:
            hyp = e["hypothesis_note"] or "—"
        rows.append([Cell(f"Table {e['table']}", "est", href=f"#{thesis_tables[e['table']]}"),
                     Cell(e["title"], "label"),
                     Cell(e["verdict"], _VERDICT_CLS[e["verdict"]]), Cell(agree, "num"),
                     worst, Cell(hyp, "label")])
    return Table("tbl-scorecard", header, rows, row_key=[e["table"] for e in entries])


def _scorecard(run: StudyRun) -> list[tuple]:
    """The scorecard: every thesis table this run compared, its verdict (reproduced, within
    1.5 under a named hypothesis, not reproduced), its rows within 1.5 and its worst ratio,
    each linked down to its table (none when the run compared no thesis table)."""
    from ..studies.as_published import load_found

    try:
        found = load_found()
    except (OSError, ValueError, KeyError, TypeError):  # the shipped file unreadable
        found = {}
    cards = scorecard([t for t in run.tables if not is_comparison(t)], found)
    entries = [e for e in cards if e["verdict"] is not None]
    if not entries:
        return []
    repeats = [e for e in cards if e["verdict"] is None]
    anchors = {str(t.table): f"h-{slug(str(t.table))}" for t in run.tables}
    n_ok = sum(e["verdict"] == REPRODUCED for e in entries)
    n_hyp = sum(e["verdict"] == UNDER_HYPOTHESIS for e in entries)
    n_fresh = sum("in the search only" in (e["hypothesis_note"] or "") for e in entries)
    text: list[Inline] = [
        f"{len(entries)} thesis table(s) compared: ", ("b", f"{n_ok} reproduced"),
        " (every row within a factor 1.5 of the thesis, or both at round-off as Tables 4.3/4.4"
        f"), {n_hyp} within 1.5 only under a named hypothesis of the as-published search "
        "(not this run's configuration; confirmed on runs the search never drew), "
        f"{len(entries) - n_ok - n_hyp} not reproduced"
        + (f" ({n_fresh} of them within 1.5 in the search but not on a fresh seed). "
           if n_fresh else ". ")
        + "Worst ours / thesis: the row farthest from 1. Each table name links to its rows."]
    if repeats:
        text.append(" Not scored (they repeat the rows of the tables above): " + ", ".join(
            f"Table {e['table']} ({', '.join(e['repeats'])})" for e in repeats) + ".")
    return [("open", "scorecard-box", "scorecard"),
            ("h", 2, "Scorecard: every compared thesis table", "scorecard"),
            ("p", text), ("table", _scorecard_table(entries, anchors)),
            ("close",)]


# --------------------------------------------------------------------------- the summary


def _published_ekf(phase: Any, turb: bool, q: str) -> Any:
    """The thesis's published mean error of its (truth-fed) EKF, or ``None``."""
    from ..studies.reference import published_value

    v = published_value(study="nominal", phase=phase, turbulence=turb, estimator="ekf",
                        quantity=f"{q}_error", statistic="mean_abs")
    return None if v is None else v.value


def _summary_table(run: StudyRun, thesis_header: str = "Thesis"
                   ) -> tuple[list[Inline], Table] | None:
    """The report's summary: the honest estimators of the nominal study (pitch and roll mean
    error, calm and turbulent, in the headline's phase; worst maximum over every case), with
    the thesis's published truth-fed EKF and our truth-fed reproduction above them."""
    from ..studies.summary import headline, honest_summary

    honest = honest_summary(run.rows)
    if not honest:
        return None
    h = headline(run)
    phase = honest[0]["phase"]
    cols = [("calm_pitch_mean_deg", "calm: pitch"), ("calm_roll_mean_deg", "calm: roll"),
            ("turbulence_pitch_mean_deg", "turbulence: pitch"),
            ("turbulence_roll_mean_deg", "turbulence: roll")]
    header = ["Estimator", "Truth-fed?", *[f"{c} mean (deg)" for _, c in cols],
              "worst max, any case (deg)", "Runs", "Label"]
    who = "published" if thesis_header == "Thesis" else "published, the thesis's aircraft"
    rows = [[Cell(f"thesis EKF ({who})", "est"), fed_cell(True),
             *[num_cell(_published_ekf(phase, turb, q))
               for turb in (False, True) for q in ("pitch", "roll")],
             num_cell(None), num_cell(None),
             Cell("the thesis's Tables 4.8-4.21: the EKF fed the true attitude", "label")]]
    cls = ["tf"]
    keys = ["ekf"]  # the thesis's EKF (its published values)
    for e in honest:
        rows.append([Cell(e["estimator"], "est", str(e.get("label", ""))), fed_cell(False),
                     *[num_cell(e.get(k)) for k, _ in cols], num_cell(e.get("worst_max_deg")),
                     num_cell(e.get("runs")), Cell(str(e.get("label", "")), "label")])
        cls.append("")
        keys.append(e["estimator"])
    text: list[Inline] = [f"Phase {phase}, mean absolute pitch and roll error over the run "
                          "(the mean over the Monte Carlo runs), calm and in turbulence, and "
                          "the largest error of any case; best first. Every estimator below "
                          "the first row runs without the truth."]
    if h.get("best_honest"):
        text += [" Best honest estimator: ", ("b", h["best_honest"]["estimator"]), " — ",
                 h["best_honest"]["text"], "."]
    return text, Table("tbl-summary", header, rows, cls, keys)


def _summary(summary: tuple[list[Inline], Table] | None) -> list[tuple]:
    """The summary section (none when the run has no honest estimator)."""
    if summary is None:
        return []
    text, table = summary
    return [("h", 2, "Summary: what each honest estimator achieves", "summary"),
            ("p", text), ("table", table)]


# --------------------------------------------------------------------------- the differences


def _difference_items(run: StudyRun, thesis_header: str) -> list[list[Inline]]:
    from ..studies.differences import DIFFERENCES

    items = []
    index = {(r["estimator"], r["phase"], bool(r["turbulence"]), r["quantity"],
              r["statistic"]): r for r in run.rows if r.get("study") == "nominal"}
    for d in DIFFERENCES:
        item: list[Inline] = [("b", f"{d['topic']}: "), f"{d['what']}."]
        cmp_ = d.get("compare")
        if cmp_:
            from ..studies.reference import published_value

            r = index.get(tuple(cmp_))
            pv = published_value(study="nominal", phase=cmp_[1], turbulence=cmp_[2],
                                 estimator=cmp_[0], quantity=cmp_[3], statistic=cmp_[4])
            if r is not None and pv is not None:
                item.append(f" This run, Phase {cmp_[1]} {'turbulence' if cmp_[2] else 'calm'}"
                            f", {cmp_[3].replace('_', ' ')} {STAT_SHORT.get(cmp_[4], cmp_[4])}"
                            f": {format_number(r['value'])} {r['unit']} against "
                            f"{format_number(pv.value)} ({thesis_header.lower()}).")
        item += [" Why: ", d["why"], " Shown by: ", d["evidence"], "."]
        items.append(item)
    return items


def _differences(run: StudyRun, thesis_header: str) -> list[tuple]:
    """Why the numbers differ from the thesis: each difference, why, and what shows it."""
    return [
        ("h", 2, "Why the numbers differ from the thesis", "differences"),
        ("p", ["Each difference between a regenerated table and the published one, "
               "why it arises, and the experiment that shows it (a test of the "
               "suite, a command, or rows and figures of this report). Equation "
               "misprints and what is implemented instead: ",
               ("code", "docs/thesis-deviations.md"), "."]),
        ("ul", _difference_items(run, thesis_header)),
    ]


# --------------------------------------------------------------------------- the tables


def _reading(run: StudyRun) -> list[tuple]:
    """How to read the tables."""
    runs_text = _runs_text(run)
    return [("h", 2, "How to read the tables", "reading"), ("ul", [
        [("b", "Thesis"), " is the value published in the thesis (— where it printed none); ",
         ("b", "Ours"), f" is the mean over the Monte Carlo runs ({runs_text} per case) and ",
         ("b", "± spread"), " their standard deviation. Minimum and maximum over the runs are in "
         "the CSV files (and in the tooltip of each value)."],
        [("b", "Ours / thesis"), " is their ratio (the ", ("code", "ratio"), " column of the "
         "CSV files), with a badge: ", ("b", "within 1.5"), " (the ratio within a factor 1.5 "
         "of 1), ", ("b", "outside 1.5"), ", or ", ("b", "round-off"), " (both values below "
         "1e-10: both exactly zero error, whatever their ratio). In the side-by-side tables a "
         "value with a thesis value carries its ratio as a tag (e.g. 0.95× thesis)."],
        ["Each thesis table keeps the thesis's rows: phase, turbulence, quantity, statistic "
         "(max_abs = maximum absolute error over the run, mean_abs = mean absolute error, rmse), "
         "unit, then the thesis value next to ours."],
        ["Rows computed with the truth as an input are shaded and marked ", ("b", TRUTH_FED),
         " in the Truth-fed? column (truth_fed is true, or the label says TRUTH-FED); "
         "honest rows read ", ("code", NOT_TRUTH_FED), "."],
        [f"Numbers have 4 significant digits; values below 1e-3 are scientific (e.g. "
         f"{format_number(2.8e-14)}: round-off, i.e. exactly zero error). Angles in deg, rates "
         "in deg/s, positions in ft (docs/conventions.md: SI inside, these units at the edges)."],
    ])]


def _thesis_tables(run: StudyRun, table_files: dict[int, str], thesis_header: str
                   ) -> list[tuple]:
    """Every thesis table this run computed, in long form; links to those it did not run."""
    blocks: list[tuple] = [("h", 2, "Thesis tables", "thesis-tables")]
    n_thesis = 0
    not_run: list[int] = []
    for i, t in enumerate(run.tables):
        if is_comparison(t):
            continue
        if not any(r.get("runs") for r in t.rows):  # published values only
            not_run.append(i)
            continue
        n_thesis += 1
        blocks.append(("h", 3, table_heading(t), f"h-{slug(str(t.table))}"))
        blocks.append(("table", long_table(t, table_files[i], thesis_header)))
    if not_run:
        parts: list[Inline] = ["Not run in this study (the CSV files hold the published "
                               "values): "]
        for j, i in enumerate(not_run):
            rel = f"tables/{table_files[i]}.csv"
            parts += [", " if j else "", ("a", f"Table {run.tables[i].table}", rel)]
        parts.append(".")
        blocks.append(("p", parts))
    elif not n_thesis:
        blocks.append(("p", ["This run has no thesis table."]))
    return blocks


def _comparison(run: StudyRun, table_files: dict[int, str]) -> list[tuple]:
    """All estimators side by side: the estimator legend, then each comparison table
    pivoted per phase and turbulence."""
    blocks: list[tuple] = [("h", 2, "All estimators side by side", "comparison")]
    blocks.append(("p", ["Every estimator ran on the same sensor logs. One table per phase and "
                         "turbulence setting: estimators as rows, the mean over the runs as "
                         "values (in the HTML report, hover a value for its spread, range and the "
                         "thesis value; the long-form CSV has them all). "
                         "The estimator keys:"]))
    blocks.append(("table", legend_table(run)))
    comparison = [(i, t) for i, t in enumerate(run.tables) if is_comparison(t)]
    for i, t in comparison:
        blocks.append(("h", 3, table_heading(t), f"h-{slug(str(t.table))}"))
        blocks.append(("p", ["Long form: ", ("a", f"tables/{table_files[i]}.csv",
                                             f"tables/{table_files[i]}.csv"), "."]))
        for title, pt in pivot_tables(t):
            blocks.append(("h", 4, title, f"h-{pt.anchor}"))
            blocks.append(("table", pt))
        for note in t.notes:
            blocks.append(("p", [("b", "Note: "), note]))
    if not comparison:
        blocks.append(("p", ["This run has no comparison table."]))
    return blocks


def _further(run: StudyRun) -> list[tuple]:
    """Further metrics: the tidy rows no table above shows."""
    blocks: list[tuple] = [("h", 2, "Further metrics", "further")]
    further = further_tables(run)
    if not further:
        blocks.append(("p", ["Every metric row of the run is shown in a table above."]))
        return blocks
    blocks.append(("p", ["Metric rows of the run that no table above shows (filter "
                         "consistency: NEES and the fraction of errors inside 3σ; trigger "
                         "counts; other estimators' positions; other studies' rows), mean "
                         "over the runs. All rows are in ", ("a", "tables/metrics.csv",
                                                              "tables/metrics.csv"), "."]))
    for title, ft in further:
        blocks.append(("h", 3, title, f"h-{ft.anchor}"))
        blocks.append(("table", ft))
    return blocks


# --------------------------------------------------------------------------- figures


def _figures(figures: Sequence[FigureInfo], figure_note: str | None) -> list[tuple]:
    """The figures, one heading and caption per kind (or why there is none)."""
    blocks: list[tuple] = [("h", 2, "Figures", "figures")]
    if figure_note:
        blocks.append(("p", [("b", "Figures were skipped: "), figure_note]))
        return blocks
    if not figures:
        blocks.append(("p", ["No figure: no case of this run kept its time histories."]))
        return blocks
    blocks.append(("p", ["Run 0 of each case that kept its time histories; PNG files under "
                         "figures/ (linked under each figure)."]))
    kind = None
    for f in figures:
        if f.kind != kind:
            kind = f.kind
            blocks.append(("h", 3, f.section, f"fig-{slug(kind)}"))
            blocks.append(("p", [f.caption]))
        blocks.append(("figure", f, f"figures/{f.path.name}"))
    return blocks


# --------------------------------------------------------------------------- configuration


def _cases_table(run: StudyRun) -> Table:
    """Every case: study, scenario, turbulence, sensors, runs, seeds, estimators, wall time."""
    crow = []
    for c in run.cases:
        k = c.config
        crow.append([Cell(str(k.study)), Cell(str(k.scenario)), Cell(yes_no(k.turbulence)),
                     Cell(str(k.sensors)), num_cell(int(k.runs)), num_cell(int(k.seed)),
                     Cell(" ".join(str(v) for v in (case_seed_sequence(c) or []))),
                     Cell(", ".join(k.estimators)), num_cell(float(c.wall_s))])
    return Table("tbl-cases", ["Study", "Scenario", "Turbulence", "Sensors", "Runs", "Seed",
                               "Seed sequence", "Estimators", "Wall (s)"], crow)


def _matplotlib_version() -> str:
    try:
        import matplotlib
    except ImportError:
        return "not installed (figures skipped)"
    return str(matplotlib.__version__)


def _environment(run: StudyRun, generated: str) -> list[tuple]:
    """The environment (package versions, when the report was written) and the timings."""
    env = [("dualarc (package version)", __version__)]
    env += [(k, v) for k, v in run.environment.items() if k != "dualarc"]
    env.append(("matplotlib", _matplotlib_version()))
    env.append(("report generated (UTC)", generated))
    return [("h", 3, "Environment", "h-environment"),
            ("table", kv_table("tbl-environment", env)),
            ("h", 3, "Timings", "h-timings"),
            ("table", kv_table("tbl-timings", list(run.timings.items()), "Seconds"))]


def _configuration(run: StudyRun, generated: str) -> list[tuple]:
    """The configuration section: the study's configuration, the cases and their seeds, how to
    reproduce the run, the environment and the timings."""
    cfg = run.config if isinstance(run.config, dict) else {"config": str(run.config)}
    return [
        ("h", 2, "Configuration, seeds, environment and timings", "configuration"),
        ("p", ["Everything below is also in ", ("a", "config.json", "config.json"),
               " (with every case's full configuration)."]),
        ("h", 3, "Study configuration", "h-study-config"),
        ("table", kv_table("tbl-config", list(cfg.items()))),
        ("h", 3, "Cases and seeds", "h-cases"),
        ("table", _cases_table(run)),
        ("p", ["Each case draws from numpy.random.default_rng(seed sequence); the "
               "same configuration and seed give the same numbers. To reproduce:"]),
        ("pre", reproduce_snippet(run)),
        *_environment(run, generated),
    ]


# --------------------------------------------------------------------------- notes


def _notes(run: StudyRun, figures: Sequence[FigureInfo], figure_note: str | None
           ) -> list[tuple]:
    """The run's notes and the tables' (each once), and why figures are missing."""
    seen: list[str] = []
    for n in [str(n) for n in run.notes] + [f"Table {t.table}: {n}" for t in run.tables
                                            for n in t.notes]:
        if n not in seen:
            seen.append(n)
    notes: list[list[Inline]] = [[n] for n in seen]
    if figure_note:
        notes.append([f"Figures were skipped: {figure_note}"])
    for n in getattr(figures, "notes", []):
        notes.append([n])
    return [("h", 2, "Notes", "notes"), ("ul", notes) if notes else ("p", ["None."])]


# --------------------------------------------------------------------------- markdown sections


def _inline_code(text: str) -> list[Inline]:
    """A paragraph's text with its `code` spans."""
    parts: list[Inline] = []
    for i, piece in enumerate(text.split("`")):
        if piece:
            parts.append(("code", piece) if i % 2 else piece)
    return parts


def markdown_blocks(md: str, anchor: str) -> list[tuple]:
    """The document blocks of a section given as simple markdown (its ``##`` heading gets
    ``anchor``; ``###`` headings, pipe tables, ``![title](file)`` figures, paragraphs)."""
    blocks: list[tuple] = []
    for chunk in (c.strip() for c in md.split("\n\n")):
        if not chunk:
            continue
        lines = chunk.splitlines()
        if chunk.startswith("## "):
            blocks.append(("h", 2, chunk[3:].strip(), anchor))
        elif chunk.startswith("### "):
            blocks.append(("h", 3, chunk[4:].strip(), f"{anchor}-{slug(chunk[4:])}"))
        elif all(line.startswith("|") for line in lines) and len(lines) >= 2:
            cells = [[c.strip() for c in line.strip().strip("|").split("|")] for line in lines]
            body = [r for r in cells[1:] if not all(set(c) <= set("-: ") for c in r)]
            blocks.append(("table", Table(f"tbl-{anchor}-{len(blocks)}", cells[0],
                                          [[Cell(c) for c in r] for r in body])))
        elif chunk.startswith("![") and "](" in chunk and chunk.endswith(")"):
            title, name = chunk[2:-1].split("](", 1)
            blocks.append(("figure", SectionFigure(title), f"figures/{Path(name).name}"))
        else:
            blocks.append(("p", _inline_code(" ".join(lines))))
    return blocks
