"""Write a study run as a report folder: HTML, Markdown, CSV tables, PNG figures, JSON config.

:func:`write_report` writes, into ``out_dir``:

``index.html``
    self-contained and readable offline: inline CSS, no scripts, fonts or other external
    resources; figures embedded as base64 PNG data URIs; every link relative.
``report.md``
    the same content as Markdown (figures as relative image links).
``tables/<id>.csv``
    every table (:func:`dualarc.studies.tables.write_csv`), and ``tables/metrics.csv`` with
    every tidy metric row of the run.
``figures/*.png``
    every figure (:mod:`dualarc.report.figures`; skipped, with a note, without matplotlib).
``config.json``
    the run's configuration, case configurations, seeds, environment, timings and notes.

Both documents are rendered here from one list of blocks (:mod:`dualarc.report.document`),
built section by section by :mod:`dualarc.report.sections`, so they carry the same content.
Numbers are printed by :func:`dualarc.report.document.format_number` (4 significant digits,
scientific for tiny or huge values).  Every row fed by the truth (``truth_fed`` or a label
containing ``TRUTH-FED``) carries a TRUTH-FED badge.
"""

from __future__ import annotations

import base64
import csv
import html
import json
import re
from datetime import UTC, datetime
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .. import __version__
from ..outputs import json_ready
from ..studies.tables import TableData, write_csv
from .document import Cell, Inline, Table
from .sections import build_document, case_seed_sequence, markdown_blocks, reproduce_snippet
from .table_views import extra_keys

if TYPE_CHECKING:
    from ..studies.study import StudyRun

__all__ = ["table_file_name", "write_report"]

#: Order and display of the tidy metric row keys (``tables/metrics.csv``).
ROW_KEYS = ("study", "scenario", "phase", "turbulence", "sensors", "gyro_bias_deg_s",
            "bias_slope_deg_s_hr", "estimator", "truth_fed", "quantity", "statistic", "unit",
            "value", "spread_std", "run_min", "run_max", "runs", "label")


# --------------------------------------------------------------------------- files


def table_file_name(table_id: str) -> str:
    """Safe CSV file stem for a table id: ``4.8`` -> ``table_4.8``, ``estimators`` kept."""
    s = re.sub(r"[^A-Za-z0-9._-]+", "_", str(table_id)).strip("._-") or "table"
    return f"table_{s}" if s[0].isdigit() else s


def _write_table_csv(table: TableData, path: Path) -> Path:
    # rows with keys beyond COLUMNS (e.g. the sensitivity grid's bias and slope) keep them,
    # before the ratio column
    return write_csv(table, path, extra_keys(table))


def _write_metrics(rows: list[dict[str, Any]], path: Path) -> Path:
    keys = list(ROW_KEYS) + sorted({k for r in rows for k in r} - set(ROW_KEYS))
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: r.get(k, "") for k in keys})
    return path


def _write_config(run, path: Path, generated: str) -> Path:
    cases = []
    for c in run.cases:
        entry = json_ready(c.config)
        cases.append(entry)
    data = {
        "name": run.name,
        "title": run.title,
        "dualarc_version": __version__,
        "generated_utc": generated,
        "config": json_ready(run.config),
        "seeds": {
            "study_seed": json_ready(run.config.get("seed") if isinstance(run.config, dict)
                                    else None),
            "cases": [{"study": c.config.study, "scenario": c.config.scenario,
                       "turbulence": bool(c.config.turbulence), "seed": int(c.config.seed),
                       "seed_sequence": case_seed_sequence(c)} for c in run.cases],
            "note": "each case draws from numpy.random.default_rng(seed_sequence); the plant "
                    "and sensor streams are spawned from it",
        },
        "cases": cases,
        "environment": json_ready(run.environment),
        "timings": json_ready(run.timings),
        "notes": json_ready(run.notes),
        "statement": run.statement,
        "reproduce": reproduce_snippet(run),
    }
    path.write_text(json.dumps(data, indent=2, allow_nan=False) + "\n")
    return path


# --------------------------------------------------------------------------- HTML

_CSS = """
:root { --tf: #b3261e; --tfbg: #fff1f0; --line: #c9cdd6; }
body { font-family: system-ui, -apple-system, "Segoe UI", Roboto, Helvetica, Arial, sans-serif;
       color: #1d1d1f; background: #fff; line-height: 1.45; margin: 0; }
main { max-width: 1250px; margin: 0 auto; padding: 1.2rem 1.5rem 3rem; }
h1 { font-size: 1.7rem; margin-bottom: .3rem; }
h2 { margin-top: 2.2rem; border-bottom: 2px solid #e3e5ea; padding-bottom: .2rem; }
h3 { margin-top: 1.6rem; }
h4 { margin: 1rem 0 .2rem; font-size: .95rem; }
.meta { color: #555; font-size: .9rem; }
.scorecard { border: 2px solid #4a5568; border-radius: 6px; padding: .4rem 1.2rem .8rem;
             margin: 1.2rem 0; }
.scorecard h2 { margin-top: .3rem; border: none; font-size: 1.25rem; }
td.v-reproduced { background: #eaf6ec; font-weight: 600; color: #1e6b2a; }
td.v-hypothesis { background: #fff8e6; font-weight: 600; color: #8a5200; }
td.v-not { background: #fdecea; font-weight: 600; color: #b3261e; }
.statement { border: 3px solid var(--tf); background: var(--tfbg); border-radius: 6px;
             padding: .8rem 1.2rem; margin: 1.2rem 0; }
.statement h2 { margin-top: .2rem; border: none; color: var(--tf); font-size: 1.25rem; }
.warn { border: 3px solid #b26a00; background: #fff8e6; border-radius: 6px;
        padding: .5rem 1.2rem; margin: 1rem 0; }
.warn h2 { margin-top: .2rem; border: none; color: #8a5200; font-size: 1.15rem; }
.wrap { overflow-x: auto; }
table { border-collapse: collapse; font-size: .82rem; margin: .4rem 0 .3rem; }
th, td { border: 1px solid var(--line); padding: .18rem .45rem; vertical-align: top; }
th { background: #f1f3f7; text-align: left; }
th.grp { text-align: center; }
td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
td.label { font-size: .74rem; color: #444; min-width: 16rem; }
td.key { white-space: nowrap; font-family: ui-monospace, Menlo, Consolas, monospace; }
td.key.sub { padding-left: 1.6rem; }
td.val { text-align: left; font-variant-numeric: tabular-nums; }
tr.kv-group td { background: #f6f8fa; font-weight: 600; }
td.est { white-space: nowrap; font-family: ui-monospace, Menlo, Consolas, monospace; }
tr.tf td { background: var(--tfbg); }
.badge { display: inline-block; background: var(--tf); color: #fff; font-weight: 700;
         font-size: .7rem; padding: .03rem .35rem; border-radius: 3px; letter-spacing: .03em; }
.tag { display: inline-block; font-size: .66rem; padding: 0 .3rem; border-radius: 3px;
       border: 1px solid; white-space: nowrap; }
.tag.m-within, .tag.m-round-off { color: #1e6b2a; background: #eaf6ec; border-color: #9ccfa5; }
.tag.m-outside { color: #8a5200; background: #fff4e0; border-color: #e2b36b; }
.files { font-size: .78rem; color: #555; margin: 0 0 .6rem; }
figure { margin: 1rem 0 1.6rem; }
figure img { max-width: 100%; height: auto; border: 1px solid #ddd; box-sizing: border-box; }
main > p, main li, figcaption, .files { overflow-wrap: anywhere; }
figcaption { font-size: .85rem; color: #333; }
code, pre { font-family: ui-monospace, Menlo, Consolas, monospace; font-size: .85em; }
pre { background: #f6f8fa; padding: .7rem; overflow-x: auto; border-radius: 4px; }
@media print { .wrap { overflow: visible; } h2 { break-after: avoid; } }
"""


def _e(text: Any) -> str:
    return html.escape(str(text), quote=True)


def _html_inline(parts: list[Inline]) -> str:
    out = []
    for p in parts:
        if isinstance(p, str):
            out.append(_e(p))
        elif p[0] == "code":
            out.append(f"<code>{_e(p[1])}</code>")
        elif p[0] == "b":
            out.append(f"<strong>{_e(p[1])}</strong>")
        elif p[0] == "a":
            out.append(f'<a href="{_e(p[2])}">{_e(p[1])}</a>')
    return "".join(out)


def _html_cell(c: Cell) -> str:
    attrs = f' class="{c.cls}"' if c.cls else ""
    if c.title:
        attrs += f' title="{_e(c.title)}"'
    body = f'<span class="badge">{_e(c.text)}</span>' if c.badge else _e(c.text)
    if c.href:
        body = f'<a href="{_e(c.href)}">{body}</a>'
    if c.tag:
        body += f' <span class="tag {_e(c.tag_cls)}">{_e(c.tag)}</span>'
    return f"<td{attrs}>{body}</td>"


def _html_table(t: Table) -> str:
    lines = ['<div class="wrap">', f'<table id="{_e(t.anchor)}">', "<thead>"]
    if t.groups and any(g for g, _ in t.groups):
        cells = "".join(f'<th class="grp" colspan="{n}">{_e(g)}</th>' if n > 1
                        else f'<th class="grp">{_e(g)}</th>' for g, n in t.groups)
        lines.append(f'<tr class="groups">{cells}</tr>')
    if t.groups and t.subheader and len(t.subheader) == len(t.header):
        lines.append("<tr>" + "".join(f'<th title="{_e(h)}">{_e(s)}</th>'
                                      for h, s in zip(t.header, t.subheader, strict=True))
                     + "</tr>")
    else:
        lines.append("<tr>" + "".join(f"<th>{_e(h)}</th>" for h in t.header) + "</tr>")
    lines.append("</thead>")
    lines.append("<tbody>")
    for i, row in enumerate(t.rows):
        cls = t.row_cls[i] if i < len(t.row_cls) else ""
        key = t.row_key[i] if i < len(t.row_key) else ""
        attrs = (f' class="{cls}"' if cls else "") + (
            f' data-estimator="{_e(key)}"' if key else "")
        lines.append(f"<tr{attrs}>" + "".join(_html_cell(c) for c in row) + "</tr>")
    lines.append("</tbody>")
    lines.append("</table>")
    lines.append("</div>")
    if t.files:
        links = " · ".join(f'<a href="{_e(h)}">{_e(x)}</a>' for x, h in t.files)
        lines.append(f'<p class="files">CSV: {links}</p>')
    for n in t.notes:
        lines.append(f'<p class="files"><strong>Note:</strong> {_e(n)}</p>')
    return "\n".join(lines)


def _render_html(blocks: list[tuple], title: str, images: dict[str, str]) -> str:
    body = []
    for b in blocks:
        kind = b[0]
        if kind == "h":
            _, level, text, anchor = b
            body.append(f'<h{level} id="{_e(anchor)}">{_e(text)}</h{level}>')
        elif kind == "p":
            cls = ' class="meta"' if not body or body[-1].startswith("<h1") else ""
            body.append(f"<p{cls}>{_html_inline(b[1])}</p>")
        elif kind == "ul":
            items = "".join(f"<li>{_html_inline(i)}</li>" for i in b[1])
            body.append(f"<ul>{items}</ul>")
        elif kind == "box":
            _, anchor, heading, paras, *rest = b
            cls = rest[0] if rest else "statement"
            inner = "".join(f"<p>{_html_inline(p)}</p>" for p in paras)
            body.append(f'<section class="{_e(cls)}" id="{_e(anchor)}">'
                        f"<h2>{_e(heading)}</h2>{inner}</section>")
        elif kind == "table":
            body.append(_html_table(b[1]))
        elif kind == "figure":
            _, fig, rel = b
            src = images.get(rel, rel)
            body.append(f'<figure><img src="{_e(src)}" alt="{_e(fig.title)}">'
                        f"<figcaption>{_e(fig.title)} · "
                        f'<a href="{_e(rel)}">{_e(rel)}</a></figcaption></figure>')
        elif kind == "pre":
            body.append(f"<pre>{_e(b[1])}</pre>")
        elif kind == "open":
            body.append(f'<section class="{_e(b[2])}" id="{_e(b[1])}">')
        elif kind == "close":
            body.append("</section>")
    return ("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
            '<meta name="viewport" content="width=device-width, initial-scale=1">\n'
            f"<title>{_e(title)}</title>\n<style>{_CSS}</style>\n</head>\n<body>\n<main>\n"
            + "\n".join(body) + "\n</main>\n</body>\n</html>\n")


# --------------------------------------------------------------------------- Markdown


def _md_text(text: Any) -> str:
    return str(text).replace("\n", " ").replace("|", "\\|")


def _md_inline(parts: list[Inline]) -> str:
    out = []
    for p in parts:
        if isinstance(p, str):
            out.append(p)
        elif p[0] == "code":
            out.append(f"`{p[1]}`")
        elif p[0] == "b":  # emphasis must not end in a space in Markdown
            text = p[1].rstrip()
            out.append(f"**{text}**" + p[1][len(text):])
        elif p[0] == "a":
            out.append(f"[{p[1]}]({p[2]})")
    return "".join(out)


def _md_cell(c: Cell) -> str:
    text = f"**{c.text}**" if c.badge else _md_text(c.text)
    if c.href:
        text = f"[{text}]({c.href})"
    return f"{text} *({_md_text(c.tag)})*" if c.tag else text


def _md_table(t: Table) -> str:
    lines = ["| " + " | ".join(_md_text(h) for h in t.header) + " |",
             "|" + "|".join("---:" if t.rows and t.rows[0][i].cls == "num" else "---"
                            for i in range(len(t.header))) + "|"]
    for row in t.rows:
        lines.append("| " + " | ".join(_md_cell(c) for c in row) + " |")
    if t.files:
        lines.append("")
        lines.append("CSV: " + " · ".join(f"[{x}]({h})" for x, h in t.files))
    for n in t.notes:
        lines.append("")
        lines.append(f"*Note:* {n}")
    return "\n".join(lines)


def _render_md(blocks: list[tuple]) -> str:
    out = []
    for b in blocks:
        kind = b[0]
        if kind == "h":
            out.append("#" * b[1] + " " + b[2])
        elif kind == "p":
            out.append(_md_inline(b[1]))
        elif kind == "ul":
            out.append("\n".join(f"- {_md_inline(i)}" for i in b[1]))
        elif kind == "box":
            _, _, heading, paras, *_rest = b
            lines = [f"> ### {heading}"]
            for p in paras:
                lines += [">", f"> {_md_inline(p)}"]
            out.append("\n".join(lines))
        elif kind == "table":
            out.append(_md_table(b[1]))
        elif kind == "figure":
            _, fig, rel = b
            out.append(f"![{fig.title}]({rel})\n\n*{fig.title}* ([{rel}]({rel}))")
        elif kind == "pre":
            out.append("```python\n" + b[1].rstrip("\n") + "\n```")
        # "open" and "close" (a framed group of blocks) have no Markdown of their own
    return "\n\n".join(out) + "\n"


# --------------------------------------------------------------------------- entry point


class _Figures(list):
    """The figures of a report, with the notes of those that failed."""

    notes: list[str]


def _data_uri(path: Path) -> str:
    data = base64.b64encode(Path(path).read_bytes()).decode("ascii")
    return f"data:image/png;base64,{data}"


def _report_phase(run: StudyRun, out: Path, executor: Any, progress: Any) -> Any:
    """The "report" phase of ``progress`` (one step per figure job, and the documents), or
    ``None``."""
    from . import figures as F

    jobs = len(F.figure_jobs(run.cases, out / "figures")) if F.matplotlib_available() else 0
    if progress is None or not hasattr(progress, "phase"):
        return None
    workers = max(1, getattr(executor, "workers", 1) if executor is not None else 1)
    return progress.phase("report", jobs + 1, unit="steps",
                          estimate_s=1.0 + 1.4 * jobs / workers)


def _write_tables(run: StudyRun, tables_dir: Path) -> dict[int, str]:
    """Write one CSV file per table and ``metrics.csv``; returns each table's file stem by
    its index in ``run.tables``."""
    used = {"metrics"}
    table_files: dict[int, str] = {}
    for i, t in enumerate(run.tables):
        stem, n = table_file_name(t.table), 2
        base = stem
        while stem in used:
            stem, n = f"{base}_{n}", n + 1
        used.add(stem)
        table_files[i] = stem
        _write_table_csv(t, tables_dir / f"{stem}.csv")
    _write_metrics(run.rows, tables_dir / "metrics.csv")
    return table_files


def _draw_figures(run: StudyRun, fig_dir: Path, executor: Any, phase: Any
                  ) -> tuple[_Figures, str | None]:
    """The figures (with the notes of those that failed) and why they were skipped (or
    ``None``)."""
    from . import figures as F

    figs = _Figures()
    figs.notes = []
    if not F.matplotlib_available():
        return figs, ("matplotlib is not installed; install the optional extra "
                      "'dualarc[plot]' and write the report again. Tables and text are "
                      "complete.")
    made, notes = F.make_figures(run.cases, fig_dir, executor=executor, progress=phase)
    figs.extend(made)
    figs.notes = notes
    return figs, None


def _array_rate_blocks(run: StudyRun, fig_dir: Path) -> tuple[list[tuple], list[Path]]:
    """The section "the array as a rate sensor" and its figure files (none without the
    run's ``array_rates`` numbers)."""
    if getattr(run, "array_rates", None) is None:
        return [], []
    from ..studies.array_section import array_rate_section

    md, made = array_rate_section(fig_dir, numbers=run.array_rates)
    return markdown_blocks(md, "array-rates"), [Path(p) for p in made]


def write_report(run: StudyRun, out_dir: str | Path, *, executor: Any = None,
                 progress: Any = None) -> Path:
    """Write the report folder of a :class:`~dualarc.studies.study.StudyRun`.

    Creates ``out_dir`` if needed and writes ``index.html``, ``report.md``,
    ``tables/<id>.csv`` (one per table) and ``tables/metrics.csv``, ``figures/*.png`` (when
    matplotlib is installed) and ``config.json``.  Returns the path of ``index.html``.
    ``executor`` (:mod:`dualarc.scale.executors`): draw the figures in its worker processes;
    ``progress``: a :class:`~dualarc.progress.Progress` (a "report" phase with the time left).
    """
    out = Path(out_dir)
    phase = _report_phase(run, out, executor, progress)
    (out / "tables").mkdir(parents=True, exist_ok=True)
    generated = datetime.now(UTC).strftime("%Y-%m-%d %H:%M:%S")
    table_files = _write_tables(run, out / "tables")
    figs, figure_note = _draw_figures(run, out / "figures", executor, phase)
    images = {f"figures/{f.path.name}": _data_uri(f.path) for f in figs}
    array_blocks, made = _array_rate_blocks(run, out / "figures")
    images.update({f"figures/{p.name}": _data_uri(p) for p in made})

    _write_config(run, out / "config.json", generated)
    blocks = build_document(run, table_files, figs, figure_note, generated, array_blocks)
    (out / "report.md").write_text(_render_md(blocks), encoding="utf-8")
    index = out / "index.html"
    index.write_text(_render_html(blocks, run.title, images), encoding="utf-8")
    if phase is not None:
        phase.advance()
        phase.finish()
    return index
