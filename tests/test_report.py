"""The report writer: files, a self-contained HTML document, TRUTH-FED marking, numbers."""

from __future__ import annotations

import base64
import csv
import json
import math
import re
import sys
from dataclasses import replace
from html.parser import HTMLParser

import numpy as np
import pytest

from dualarc.report import figures as F
from dualarc.report.document import format_number, is_truth_fed
from dualarc.report.render import table_file_name, write_report
from dualarc.studies.feasibility import StudyConfig
from dualarc.studies.study import run_nominal
from dualarc.studies.tables import COLUMNS, RATIO_COLUMN, ratio, row_match

HAVE_MPL = F.matplotlib_available()
PNG = b"\x89PNG\r\n\x1a\n"
VOID = {"area", "base", "br", "col", "embed", "hr", "img", "input", "link", "meta", "source",
        "track", "wbr"}
PER_CASE = ("attitude", "bias", "error_bounds", "accelerometers", "complementary")


class Doc(HTMLParser):
    """Minimal DOM facts: tag balance, images, links, ids, tables (cells with attributes)."""

    def __init__(self, text: str):
        super().__init__(convert_charrefs=True)
        self.stack: list[str] = []
        self.errors: list[str] = []
        self.opened: dict[str, int] = {}
        self.closed: dict[str, int] = {}
        self.imgs: list[str] = []
        self.hrefs: list[str] = []
        self.ids: set[str] = set()
        self.tags: set[str] = set()
        self.tables: dict[str, dict] = {}
        self.text: list[str] = []
        self.statement = ""
        self._in_statement = 0
        self._table = self._row = self._cell = None
        self._head = False
        self.feed(text)
        self.close()

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        self.tags.add(tag)
        self.opened[tag] = self.opened.get(tag, 0) + 1
        if a.get("id"):
            assert a["id"] not in self.ids, f"duplicate id {a['id']}"
            self.ids.add(a["id"])
        if tag not in VOID:
            self.stack.append(tag)
            if self._in_statement:
                self._in_statement += 1
            elif tag == "section" and "statement" in (a.get("class") or ""):
                self._in_statement = 1
        if tag == "img":
            self.imgs.append(a.get("src", ""))
        elif tag == "a":
            self.hrefs.append(a.get("href", ""))
        elif tag == "table":
            self._table = {"id": a.get("id"), "head": [], "rows": []}
            self.tables[a.get("id")] = self._table
        elif tag == "thead":
            self._head = True
        elif tag == "tbody":
            self._head = False
        elif tag == "tr" and self._table is not None:
            self._row = {"attrs": a, "cells": []}
        elif tag in ("td", "th") and self._row is not None:
            self._cell = {"attrs": a, "text": ""}

    def handle_endtag(self, tag):
        if tag in VOID:
            return
        self.closed[tag] = self.closed.get(tag, 0) + 1
        if not self.stack or self.stack[-1] != tag:
            self.errors.append(f"</{tag}> closes <{self.stack[-1] if self.stack else None}>")
            if tag in self.stack:
                while self.stack.pop() != tag:
                    pass
        else:
            self.stack.pop()
        if self._in_statement:
            self._in_statement -= 1
        if tag in ("td", "th") and self._cell is not None:
            self._row["cells"].append(self._cell)
            self._cell = None
        elif tag == "tr" and self._row is not None:
            (self._table["head"] if self._head else self._table["rows"]).append(self._row)
            self._row = None
        elif tag == "table":
            self._table = None

    def handle_data(self, data):
        self.text.append(data)
        if self._cell is not None:
            self._cell["text"] += data
        if self._in_statement:
            self.statement += data


def _norm(s: str) -> str:
    return " ".join(s.split())


@pytest.fixture(scope="module")
def run():
    return run_nominal(StudyConfig(runs=1, scenarios=("phase1",)))


@pytest.fixture(scope="module")
def report(run, tmp_path_factory):
    out = tmp_path_factory.mktemp("report") / "nested" / "out"  # created by write_report
    index = write_report(run, out)
    return out, index


@pytest.fixture(scope="module")
def doc(report):
    return Doc(report[1].read_text(encoding="utf-8"))


# --------------------------------------------------------------------------- formatting


def test_format_number():
    assert format_number(2.8e-14) == "2.8e-14"
    assert format_number(2.5443e-14) == "2.544e-14"
    assert format_number(3.4194) == "3.419"
    assert format_number(0.2) == "0.2"
    assert format_number(0.0012345) == "0.001234"
    assert format_number(12345.6) == "12346"
    assert format_number(1.5e7) == "1.5e+07"
    assert format_number(-0.5) == "-0.5"
    assert format_number(0.0) == "0"
    assert format_number(10) == "10"
    assert format_number(float("nan")) == "—"
    assert format_number(None) == "—"


def test_table_file_names():
    assert table_file_name("4.8") == "table_4.8"
    assert table_file_name("4.37-4.42") == "table_4.37-4.42"
    assert table_file_name("estimators") == "estimators"
    assert table_file_name("4.34-4.36 study A") == "table_4.34-4.36_study_A"
    assert table_file_name("../x/y") == "x_y"


# --------------------------------------------------------------------------- files


def test_files_written(run, report):
    out, index = report
    assert index == out / "index.html" and index.is_file()
    assert (out / "report.md").is_file()
    for t in run.tables:
        path = out / "tables" / f"{table_file_name(t.table)}.csv"
        with path.open() as fh:
            rows = list(csv.DictReader(fh))
        assert len(rows) == len(t.rows), t.table
        assert tuple(rows[0])[: len(COLUMNS)] == COLUMNS
        assert tuple(rows[0])[-1] == RATIO_COLUMN  # added after every other column
    with (out / "tables" / "metrics.csv").open() as fh:
        metrics = list(csv.DictReader(fh))
    assert len(metrics) == len(run.rows)
    assert float(metrics[0]["value"]) == pytest.approx(run.rows[0]["value"], rel=1e-12)


def test_config_json_reproduces(run, report):
    cfg = json.loads((report[0] / "config.json").read_text())
    for key in ("config", "cases", "seeds", "environment", "timings", "notes",
                "dualarc_version"):
        assert key in cfg
    assert len(cfg["cases"]) == len(run.cases)
    assert cfg["cases"][0]["scenario"] == run.cases[0].config.scenario
    assert cfg["cases"][0]["seed"] == run.cases[0].config.seed
    assert cfg["seeds"]["cases"][0]["seed_sequence"] == run.cases[0].config.seed_sequence()
    assert cfg["notes"] == run.notes
    rebuilt = StudyConfig(**{k: tuple(v) if isinstance(v, list) else v
                             for k, v in cfg["config"].items()})
    assert rebuilt == StudyConfig(runs=1, scenarios=("phase1",))


def test_figure_files(run, report):
    if not HAVE_MPL:
        pytest.skip("matplotlib not installed")
    figs = report[0] / "figures"
    names = {p.name for p in figs.glob("*.png")}
    for c in run.cases:
        if c.data:
            for kind in PER_CASE:
                assert f"{kind}_{F.case_tag(c)}.png" in names
    assert {"loads.png", "turbulence.png", "dead_reckoning.png"} <= names
    for name in names:
        assert (figs / name).read_bytes()[:8] == PNG


def test_loads_figure_is_labelled_truth_fed(report):
    """The imposed loads come from the signal-differencing array given the true attitude: the
    figure's title (the image's alt text and figcaption) and caption say TRUTH-FED."""
    if not HAVE_MPL:
        pytest.skip("matplotlib not installed")
    _, _, title, caption = next(g for g in F._GRIDS if g[0] == "loads")
    assert "TRUTH-FED" in title and "TRUTH-FED" in caption
    html = report[1].read_text(encoding="utf-8")
    alts = re.findall(r'alt="(Imposed loads[^"]*)"', html)
    assert alts and all("TRUTH-FED" in a for a in alts), alts
    caps = re.findall(r"<figcaption>(Imposed loads[^<]*)", html)
    assert caps and all("TRUTH-FED" in c for c in caps), caps


# --------------------------------------------------------------------------- HTML


def test_html_well_formed(doc):
    assert not doc.errors, doc.errors[:5]
    assert doc.stack == []
    for tag in ("html", "head", "body", "table", "tr", "td", "section", "figure"):
        assert doc.opened.get(tag, 0) == doc.closed.get(tag, 0), tag
    assert doc.opened["html"] == doc.opened["body"] == 1
    assert doc.opened["table"] >= 10


def test_html_self_contained(doc, report):
    text = report[1].read_text(encoding="utf-8")
    assert "<style>" in text
    assert not {"script", "link", "iframe", "object", "embed"} & doc.tags
    for url in doc.imgs + doc.hrefs:
        assert not re.match(r"^([a-z]+:)?//", url, re.I), url
    assert "@import" not in text and "url(" not in text.split("<body>")[0]


def test_images_embedded(doc, report):
    out = report[0]
    for src in doc.imgs:
        if src.startswith("data:"):
            assert src.startswith("data:image/png;base64,")
            assert base64.b64decode(src.split(",", 1)[1])[:8] == PNG
        else:
            assert (out / src).is_file(), src
    if HAVE_MPL:
        pngs = sorted((out / "figures").glob("*.png"))
        assert len(doc.imgs) == len(pngs) > 0
        assert all(s.startswith("data:") for s in doc.imgs)
        for p in pngs:  # every figure file is linked from both documents
            assert f"figures/{p.name}" in doc.hrefs
            assert f"](figures/{p.name})" in (out / "report.md").read_text()


def test_links_resolve(doc, report):
    out = report[0]
    assert doc.hrefs
    for href in doc.hrefs:
        if href.startswith("#"):
            assert href[1:] in doc.ids, href
        else:
            assert (out / href).is_file(), href
    for href in ("report.md", "config.json", "tables/metrics.csv"):
        assert href in doc.hrefs
    md = (out / "report.md").read_text()
    for href in re.findall(r"\]\(([^)#][^)]*)\)", md):
        assert (out / href).is_file(), href


def test_statement_boxed(run, doc, report):
    assert _norm(run.statement) in _norm(doc.statement)
    assert "tests/test_thesis_array.py" in doc.statement
    assert _norm(run.statement) in _norm((report[0] / "report.md").read_text())
    # said once: the statement and one line of the tables it concerns, nothing repeated
    assert doc.statement.count("test_thesis_array.py") == 1
    assert doc.statement.count("TRUTH-FED") == run.statement.count("TRUTH-FED")
    html = report[1].read_text(encoding="utf-8")
    box = html.split('<section class="statement"', 1)[1].split("</section>", 1)[0]
    assert box.count("<p>") == 2


def test_scorecard_verdicts():
    from dualarc.studies.summary import (
        NOT_REPRODUCED,
        REPRODUCED,
        UNDER_HYPOTHESIS,
        scorecard,
    )
    from dualarc.studies.tables import TableData

    def t(tid, pairs):
        return TableData(tid, f"T{tid}", [{"thesis": th, "ours": o, "runs": 2,
                                           "quantity": f"{th}:{o}"} for th, o in pairs])

    def conf(ratio):
        return {"runs": 20, "seed": 0, "seed_stream": "confirmation", "max_ratio": ratio,
                "within_1_5": ratio <= 1.5}

    search = {"runs": 10, "seed": 0}
    found = {"4.8": {"within_1_5": True, "configuration": "reference_delay=1",
                     "hypotheses": {"reference_delay": 1}, "max_ratio": 1.26,
                     "rows_compared": 8, "configurations_tried": 128, "search": search,
                     "confirmation": conf(1.34)},
             "4.14": {"within_1_5": True, "configuration": "a=1, b=2", "max_ratio": 1.27,
                      "rows_compared": 4, "configurations_tried": 128, "search": search},
             "4.15": {"within_1_5": True, "configuration": "c=3", "max_ratio": 1.3,
                      "search": search, "confirmation": conf(1.2)},
             "4.41": {"within_1_5": True, "configuration": "cf_tau=3.0", "max_ratio": 1.29,
                      "search": search, "confirmation": conf(2.56)},
             "4.42": {"within_1_5": False, "configuration": "x", "max_ratio": 2.4},
             "4.9": {"within_1_5": False, "configuration": "y", "max_ratio": 2.6}}
    cards = scorecard([t("4.3", [(2.8e-14, 2.5e-14), (5e-15, 4e-14)]),  # round-off
                       t("4.1", [(1.0, 1.2), (2.0, 1.5)]),
                       t("4.8", [(1.0, 0.05), (1.0, 1.0)]),
                       t("4.9", [(1.0, 4.0), (1.0, 0.5)]),
                       t("4.41-4.42", [(1.0, 3.0)]),
                       t("4.14", [(1.0, 3.1)]),  # within 1.5 in the search, no confirmation
                       t("4.15", [(1.0, 3.2)]),
                       t("4.20", [(math.nan, 1.0)]),  # nothing to compare: left out
                       t("4.5", [(2.8e-14, 2.5e-14), (1.0, 1.2)])], found)  # repeats
    by = {c["table"]: c for c in cards}
    assert list(by) == ["4.3", "4.1", "4.8", "4.9", "4.41-4.42", "4.14", "4.15", "4.5"]
    assert by["4.5"]["verdict"] is None and by["4.5"]["repeats"] == ["4.1", "4.3"]
    assert by["4.3"]["verdict"] == REPRODUCED and by["4.3"]["worst_ratio"] is None
    assert by["4.3"]["round_off"] == 2  # 8x apart, both exactly zero error
    assert by["4.1"]["verdict"] == REPRODUCED and by["4.1"]["worst_ratio"] == 0.75
    assert by["4.8"]["verdict"] == UNDER_HYPOTHESIS and by["4.8"]["worst_ratio"] == 0.05
    # the claim names its rows compared, its switches, the configurations searched and the
    # out-of-sample factor
    assert by["4.8"]["hypothesis"] == (
        "reference_delay=1 (1 switch chosen from 128 configurations searched, 8 rows "
        "compared; worst factor 1.26 in the search, 10 runs, seed 0; 1.34 out of sample, 20 "
        "runs on the seed stream 'confirmation' the search never drew)")
    assert by["4.8"]["hypothesis_max_ratio"] == 1.34
    assert by["4.15"]["verdict"] == UNDER_HYPOTHESIS
    # within 1.5 in the search only: not reproduced, and said so
    assert by["4.14"]["verdict"] == NOT_REPRODUCED
    assert "in the search only, not reproduced on a fresh seed" in by["4.14"][
        "hypothesis_note"] and "not confirmed out of sample" in by["4.14"]["hypothesis_note"]
    assert "2 switches" in by["4.14"]["hypothesis_note"]
    assert by["4.8"]["agree"] == 1 and by["4.8"]["rows"] == 2
    assert by["4.9"]["verdict"] == NOT_REPRODUCED and by["4.9"]["worst_ratio"] == 4.0
    assert by["4.41-4.42"]["verdict"] == NOT_REPRODUCED  # 4.42 misses under any
    assert "Table 4.41 within 1.5 in the search only" in by["4.41-4.42"]["hypothesis_note"]
    assert "2.56 out of sample" in by["4.41-4.42"]["hypothesis_note"]


def test_scorecard_at_the_top(run, doc, report):
    """The scorecard comes before the finding and every section; one row per compared
    thesis table, each linked down to its table, with its verdict and worst ratio."""
    html = report[1].read_text(encoding="utf-8")
    assert html.index('id="scorecard"') < html.index('class="statement"')
    assert html.index('id="scorecard"') < html.index('id="summary"')
    card = doc.tables["tbl-scorecard"]
    rows = {row["attrs"]["data-estimator"]: [c["text"] for c in row["cells"]]
            for row in card["rows"]}
    compared = [t.table for t, _ in _thesis_tables(run, doc)
                if any(row_match(r["ours"], r["thesis"]) for r in t.rows)]
    # Tables 4.5/4.6 repeat the rows of 4.1-4.4 (the README: not compared): not scored
    assert list(rows) == [t for t in compared if t not in ("4.5", "4.6")]
    assert "Table 4.5 (4.1, 4.3)" in html and "Table 4.6 (4.2, 4.4)" in html
    verdict = _col(card, "Verdict")
    # Tables 4.3/4.4 reproduced (at round-off, as the README says); 4.8 only under the
    # configuration the as-published search found
    assert rows["4.3"][verdict] == rows["4.4"][verdict] == "reproduced"
    assert rows["4.8"][verdict] == "within 1.5 under a named hypothesis"
    assert "reference_delay=1" in rows["4.8"][_col(card, "Under the named hypothesis "
                                                         "(as-published search)")]
    assert rows["4.3"][_col(card, "Worst ours / thesis")] == "round-off"
    worst = rows["4.1"][_col(card, "Worst ours / thesis")].split()
    t41 = next(t for t in run.tables if t.table == "4.1")
    ratios = [ratio(r["ours"], r["thesis"]) for r in t41.rows]
    assert float(worst[0]) == pytest.approx(max(ratios, key=lambda q: abs(math.log(q))),
                                            rel=1e-3)
    assert " ".join(worst[1:]) in ("within 1.5", "outside 1.5")
    for tid in rows:  # each links down to its table
        assert f"#h-{re.sub(r'[^a-z0-9]+', '-', tid.lower()).strip('-')}" in doc.hrefs
    md = (report[0] / "report.md").read_text()
    assert md.index("## Scorecard") < md.index("### Finding")
    assert "| [Table 4.3](#h-4-3) |" in md


def _col(table: dict, name: str) -> int:
    head = table["head"][-1]["cells"]
    names = [c["attrs"].get("title") or c["text"] for c in head]
    return names.index(name)


def test_truth_fed_marking(run, doc):
    fed = {r["estimator"] for r in run.rows if is_truth_fed(r)}
    honest = {r["estimator"] for r in run.rows} - fed
    assert "ekf" in fed and "mekf_gnss" in honest and "array_sd_closed_loop" in honest
    seen = {"fed": 0, "honest": 0}
    for t in doc.tables.values():
        try:
            k = _col(t, "Truth-fed?")
        except ValueError:
            continue
        for row in t["rows"]:
            est = row["attrs"].get("data-estimator")
            if est is None:
                continue
            texts = [c["text"] for c in row["cells"]] + [c["attrs"].get("title") or ""
                                                          for c in row["cells"]]
            if est in fed:
                assert row["cells"][k]["text"] == "TRUTH-FED", (t["id"], est)
                assert "tf" in (row["attrs"].get("class") or "")
                seen["fed"] += 1
            else:
                assert est in honest, est
                assert row["cells"][k]["text"] == "no", (t["id"], est)
                assert not any("TRUTH-FED" in s for s in texts), (t["id"], est)
                seen["honest"] += 1
    assert seen["fed"] > 20 and seen["honest"] > 5


def _thesis_tables(run, doc):
    """(TableData, parsed HTML table) of the thesis tables that were run."""
    out = []
    for t in run.tables:
        if t.table == "estimators":
            continue
        anchor = f"tbl-{re.sub(r'[^a-z0-9]+', '-', t.table.lower()).strip('-')}"
        if not any(r["runs"] for r in t.rows):  # e.g. Phase II tables of a Phase I run
            assert anchor not in doc.tables
            assert f"tables/{table_file_name(t.table)}.csv" in doc.hrefs
            continue
        out.append((t, doc.tables[anchor]))
    assert len(out) >= 6
    return out


def test_thesis_table_rows_marked_row_by_row(run, doc):
    for t, html_t in _thesis_tables(run, doc):
        k = _col(html_t, "Truth-fed?")
        assert len(html_t["rows"]) == len(t.rows)
        for row, r in zip(html_t["rows"], t.rows, strict=True):
            assert (row["cells"][k]["text"] == "TRUTH-FED") == is_truth_fed(r)


def test_numbers_match_rows(run, doc):
    checked = 0
    for t, html_t in _thesis_tables(run, doc):
        cols = {name: _col(html_t, name) for name in ("Thesis", "Ours (mean)",
                                                       "± spread (std)", "Quantity")}
        for row, r in zip(html_t["rows"], t.rows, strict=True):
            cells = [c["text"] for c in row["cells"]]
            assert cells[cols["Quantity"]] == r["quantity"]
            for name, key in (("Thesis", "thesis"), ("Ours (mean)", "ours"),
                              ("± spread (std)", "spread")):
                text = cells[cols[name]]
                if key == "spread" and r["runs"] <= 1:  # one run: no spread, not 0
                    assert text == "—"
                    continue
                assert text == format_number(r[key])
                if math.isnan(r[key]):
                    assert text == "—"
                else:
                    assert float(text) == pytest.approx(r[key], rel=1e-3, abs=1e-300)
                checked += 1
    assert checked > 50
    # the comparison pivot: estimators as rows, quantity x statistic as columns
    est = next(t for t in run.tables if t.table == "estimators")
    pivot = doc.tables["tbl-estimators-i-calm"]
    k = _col(pivot, "pitch error max (deg)")
    values = {r["estimator"]: r["ours"] for r in est.rows
              if (r["phase"], r["turbulence"], r["quantity"], r["statistic"]) ==
              ("I", "no", "pitch_error", "max_abs")}
    rows = {row["attrs"]["data-estimator"]: row["cells"][k]["text"] for row in pivot["rows"]}
    assert rows.keys() == values.keys()
    for name, v in values.items():
        assert rows[name].split()[0] == format_number(v)  # then the ratio tag, if any


# --------------------------------------------------------------------------- ratios


def test_ratio_and_row_match():
    assert ratio(3.0, 2.0) == 1.5 and math.isnan(ratio(1.0, math.nan))
    assert math.isnan(ratio(1.0, 0.0)) and math.isnan(ratio(None, 1.0))
    assert row_match(3.0, 2.0) == "within" and row_match(2.0, 3.0) == "within"
    assert row_match(3.01, 2.0) == "outside" and row_match(1.0, 1.6) == "outside"
    assert row_match(1e-13, 2.8e-14) == "round-off"  # Tables 4.3/4.4: zero error both
    assert row_match(1e-3, 2.8e-14) == "outside"
    assert row_match(1.0, math.nan) is None and row_match(math.nan, 1.0) is None


def test_ratio_column_in_every_table_csv(run, report):
    """Every table's CSV ends with ``ratio`` = ours / thesis; the other columns are as
    before (the columns of COLUMNS, then a table's extra keys)."""
    checked = 0
    for t in run.tables:
        path = report[0] / "tables" / f"{table_file_name(t.table)}.csv"
        with path.open() as fh:
            rows = list(csv.DictReader(fh))
        for got, r in zip(rows, t.rows, strict=True):
            want = ratio(r["ours"], r["thesis"])
            if math.isnan(want):
                assert got[RATIO_COLUMN] == "nan"
            else:
                assert float(got[RATIO_COLUMN]) == want
                assert float(got["ours"]) / float(got["thesis"]) == pytest.approx(want)
                checked += 1
    assert checked > 20


def test_ratio_cell_in_every_thesis_table(run, doc, report):
    md = (report[0] / "report.md").read_text()
    seen = set()
    for t, html_t in _thesis_tables(run, doc):
        k = _col(html_t, "Ours / thesis")
        for row, r in zip(html_t["rows"], t.rows, strict=True):
            text = row["cells"][k]["text"].split()
            assert text[0] == format_number(ratio(r["ours"], r["thesis"]))
            match = row_match(r["ours"], r["thesis"])
            badge = {"within": "within 1.5", "outside": "outside 1.5",
                     "round-off": "round-off", None: ""}[match]
            assert " ".join(text[1:]) == badge
            seen.add(match)
    assert {"within", "outside", "round-off"} <= seen  # 4.3/4.4 at round-off
    # Markdown: the ratio and its badge beside ours
    t = next(t for t in run.tables if t.table == "4.8")
    r = t.rows[0]
    q = format_number(ratio(r["ours"], r["thesis"]))
    side = "within" if row_match(r["ours"], r["thesis"]) == "within" else "outside"
    assert any(line.startswith(f"| {r['phase']} | {r['turbulence']} | ekf | {r['quantity']} ")
               and f"| {q} *({side} 1.5)* |" in line for line in md.splitlines())


def test_ratio_tag_in_comparison_pivot(run, doc):
    """The pivot's values with a thesis value carry their ratio as a tag (ekf); the others
    (the honest estimators: the thesis has none) carry none."""
    est = next(t for t in run.tables if t.table == "estimators")
    pivot = doc.tables["tbl-estimators-i-calm"]
    k = _col(pivot, "pitch error max (deg)")
    cells = {row["attrs"]["data-estimator"]: row["cells"][k]["text"] for row in pivot["rows"]}
    r = next(r for r in est.rows if (r["estimator"], r["phase"], r["turbulence"], r["quantity"],
                                     r["statistic"]) == ("ekf", "I", "no", "pitch_error",
                                                         "max_abs"))
    assert cells["ekf"] == (f"{format_number(r['ours'])} "
                            f"{format_number(ratio(r['ours'], r['thesis']))}× thesis")
    assert cells["mekf_gnss"].split() == [cells["mekf_gnss"].strip()]


def test_markdown_tables(run, report):
    md = (report[0] / "report.md").read_text()
    assert md.startswith(f"# {run.title}")
    t = next(t for t in run.tables if t.table == "4.8")
    assert "### Table 4.8:" in md
    r = t.rows[0]
    line = next(x for x in md.splitlines()
                if x.startswith(f"| {r['phase']} | {r['turbulence']} | ekf | {r['quantity']} "
                                f"| {r['statistic']} |"))
    assert f"| {format_number(r['ours'])} |" in line and "**TRUTH-FED**" in line
    assert "| mekf_gnss | no |" in md


# --------------------------------------------------------------------------- degraded


def test_without_matplotlib(run, tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # import matplotlib -> ImportError
    assert not F.matplotlib_available()
    index = write_report(run, tmp_path / "r")
    html = index.read_text(encoding="utf-8")
    d = Doc(html)
    assert not d.errors and not d.imgs
    assert "Figures were skipped" in html
    assert "Figures were skipped" in (tmp_path / "r" / "report.md").read_text()
    assert not list((tmp_path / "r").glob("figures/*.png"))
    assert (tmp_path / "r" / "tables" / "table_4.8.csv").is_file()
    assert (tmp_path / "r" / "config.json").is_file()


def test_cases_with_missing_data(run, tmp_path):
    if not HAVE_MPL:
        pytest.skip("matplotlib not installed")
    drop = {"ekf", "complementary_filter", "dead_reckoning", "arr_sd", "mekf_gnss"}
    cases = [replace(c, data={k: v for k, v in c.data.items() if k not in drop})
             for c in run.cases]
    figs, notes = F.make_figures(cases, tmp_path / "f")
    assert not notes
    kinds = {f.kind for f in figs}
    assert {"attitude", "bias", "accelerometers", "turbulence"} <= kinds
    assert not kinds & {"complementary", "loads", "dead_reckoning", "error_bounds"}
    # no case data at all (and no array section, which has its own figure): the report says
    # so and has no image
    bare = replace(run, cases=[replace(c, data={}) for c in run.cases], array_rates=None)
    html = write_report(bare, tmp_path / "bare").read_text(encoding="utf-8")
    assert "<img" not in html and "No figure" in html


def test_quick_and_jsbsim_reports_say_so_at_the_top(tmp_path):
    from dualarc.plant.jsbsim_plant import jsbsim_available

    if not jsbsim_available():
        pytest.skip("jsbsim is not installed (pip install jsbsim)")
    run = run_nominal(StudyConfig(plant="jsbsim", runs=1, scenarios=("phase1",),
                                  turbulence=(False,), duration=2.0), quick=True)
    assert "JSBSim" in run.title and "regenerated" not in run.title
    index = write_report(run, tmp_path / "r")
    doc = Doc(index.read_text())
    text = _norm(" ".join(doc.text))
    top = text[: text.index("Finding:")]
    assert "QUICK run" in top and "JSBSim's f16, not the thesis's aircraft" in top
    assert "Thesis (its aircraft)" in text
    md = (tmp_path / "r" / "report.md").read_text()
    assert md.index("QUICK run") < md.index("### Finding")


def test_array_rate_section(run, report, doc):
    """The nominal study carries the section "the array as a rate sensor" (issue 14): its
    numbers are the study's own, beside the thesis's claim, each row labelled."""
    nums = run.array_rates
    assert nums is not None and nums["runs"] == run.config["runs"]
    md = (report[0] / "report.md").read_text(encoding="utf-8")
    assert "## The array as a rate sensor" in md and "(#array-rates)" in md
    section = md.split("## The array as a rate sensor", 1)[1].split("\n## ", 1)[0]
    bound = " / ".join(format(x, ".3g") for x in nums["thesis_device"]["crb"])
    assert f"Cramer-Rao bound (1 sigma) | honest | {bound} |" in section
    assert "| TRUTH-FED (published) |" in section  # the thesis's claim, labelled
    rows = [r for r in section.splitlines() if r.startswith("| ") and "---" not in r][1:]
    assert rows and all(("| honest |" in r) or ("TRUTH-FED" in r) for r in rows)
    assert _norm("The array as a rate sensor") in _norm(" ".join(doc.text))
    if HAVE_MPL:
        assert (report[0] / "figures" / "array_rates_section.png").is_file()
        assert "](figures/array_rates_section.png)" in section


# --------------------------------------------------------------------------- figures, config


def _png_size(path) -> tuple[int, int]:
    head = path.read_bytes()[:24]
    assert head[:8] == PNG
    return int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")


def test_figures_are_large(report):
    """Every figure at least 1000 px wide (shown at about its size in the HTML, main is
    1250 px), so that its fonts (9 to 13 pt at 110 dpi) read without zooming."""
    if not HAVE_MPL:
        pytest.skip("matplotlib not installed")
    sizes = {p.name: _png_size(p) for p in (report[0] / "figures").glob("*.png")}
    assert sizes and all(w >= 1000 for w, _ in sizes.values()), sizes
    assert F.DPI >= 100


def test_unwrapped_angles():
    """A roll through +-180 deg is drawn as one line, not as jumps between +180 and -180."""
    roll = np.radians(np.array([170.0, 179.0, -179.0, -170.0, math.nan, -160.0]))
    got = F.unwrapped_deg(roll)
    assert got[:4] == pytest.approx([170.0, 179.0, 181.0, 190.0])
    assert math.isnan(got[4]) and got[5] == pytest.approx(200.0)
    assert np.all(np.abs(np.diff(got[:4])) < 20)


def test_truth_fed_traces_drawn_on_top_of_the_truth():
    """The truth is a light band drawn first; the TRUTH-FED estimates (which follow it) are
    dashed or dash-dotted and drawn above every other line."""
    STYLE, TRUTH_STYLE = F.STYLE, F.TRUTH_STYLE
    fed = [k for k, (label, _) in STYLE.items() if "TRUTH-FED" in label]
    assert set(fed) == {"ekf", "mekf_reference"}
    top = min(STYLE[k][1]["zorder"] for k in fed)
    assert all(st["zorder"] < top for k, (_, st) in STYLE.items() if k not in fed)
    assert all(STYLE[k][1].get("ls") not in (None, "-") for k in fed)
    assert TRUTH_STYLE["zorder"] < min(st["zorder"] for _, st in STYLE.values())


def test_attitude_figure_shows_errors(run, tmp_path):
    """The attitude figure has an error panel (estimate minus truth) under each angle."""
    if not HAVE_MPL:
        pytest.skip("matplotlib not installed")
    case = next(c for c in run.cases if c.data)
    path = F.attitude_tracking(case, tmp_path)
    w, h = _png_size(path)
    assert w >= 1000 and h > w * 0.8  # four panels: pitch, its error, roll, its error


def test_config_table_key_value(run, doc, report):
    """The study configuration: each value in the cell beside its key (left-aligned), the
    hypotheses one row per setting, no Python dict repr."""
    t = doc.tables["tbl-config"]
    rows = {r["cells"][0]["text"]: r["cells"][1] for r in t["rows"]}
    assert rows["runs"]["text"] == "1" and rows["seed"]["text"] == "0"
    assert all("num" not in (c["attrs"].get("class") or "") for c in rows.values())
    hyp = run.config["hypotheses"]
    assert isinstance(hyp, dict) and hyp
    assert rows["hypotheses"]["text"] == f"{len(hyp)} settings:"
    for k, v in hyp.items():
        cell = rows[f"hypotheses: {k}"]["text"]
        assert cell == ("(none)" if v is None else format_number(v) if isinstance(v, float)
                        else str(v)), k
    assert not any("{" in c["text"] for c in rows.values())
    md = (report[0] / "report.md").read_text()
    section = md.split("### Study configuration", 1)[1].split("###", 1)[0]
    assert "{'" not in section and "| hypotheses: reference_delay |" in section


def test_gitignore_lists_the_default_output_folders():
    """Every default output folder of the command line (``dualarc-*``) is ignored by git."""
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    names = set()
    for p in (root / "src" / "dualarc" / "commands").glob("*.py"):
        names |= set(re.findall(r'"(dualarc-[a-z]+)"', p.read_text()))
    assert {"dualarc-out", "dualarc-report", "dualarc-sweeps"} <= names
    ignored = set((root / ".gitignore").read_text().split())
    assert {f"{n}/" for n in names} <= ignored
