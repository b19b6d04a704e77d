"""The mechanics of ``benchmarks/refresh_docs.py`` (the claims registry that re-measures the
documents' figures): locating a claimed number, agreeing at its printed precision, one run
per measurement, the statuses; and every registered claim still finds its number."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

import refresh_docs as R  # noqa: E402


@pytest.fixture
def docs(tmp_path):
    (tmp_path / "doc.md").write_text(
        "# Figures\n\n"
        "The filter's error is 5.77 deg (mean 0.68).\n"
        "| row | calm | turbulence |\n"
        "|---|---|---|\n"
        "| the one filter, default | 1.70 / 1.33 | 5.8 / 2.1 |\n"
        "It runs at 1.31 M samples/s.\n")
    return tmp_path


def test_a_claim_is_found_by_its_group_or_as_the_nth_number_of_its_row(docs):
    assert R.locate(R.Claim("a", "doc.md", r"error is ([\d.]+) deg", "m", "x"), docs) == (
        3, "5.77")
    row = R.Claim("b", "doc.md", r"^\| the one filter[^|]*\|", "m", "x", nth=2)
    assert R.locate(row, docs) == (6, "5.8")
    assert R.locate(R.Claim("c", "doc.md", r"no such text ([\d.]+)", "m", "x"), docs) is None
    assert R.locate(R.Claim("d", "doc.md", r"^\| the one filter[^|]*\|", "m", "x", nth=9),
                    docs) is None
    assert R.locate(R.Claim("e", "missing.md", r"(\d)", "m", "x"), docs) is None


def test_agreement_is_at_the_printed_precision_or_a_relative_tolerance():
    assert R.agrees("5.77", 5.7723, None) and R.agrees("5.77", 5.765, None)
    assert not R.agrees("5.77", 5.7751, None) and not R.agrees("5.8", 5.77 - 0.03, None)
    assert R.agrees("24", 24.4, None) and not R.agrees("24", 24.6, None)
    assert R.agrees("2.5e-14", 2.54e-14, None) and not R.agrees("2.5e-14", 2.56e-14, None)
    assert R.agrees("1.31", 0.8, 0.4) and not R.agrees("1.31", 0.7, 0.4)
    assert not R.agrees("1.31", float("nan"), None) and not R.agrees("n/a", 1.0, None)


def test_check_measures_once_and_reports_every_status(docs):
    calls = []

    def fake():
        calls.append(1)
        return {"err": 5.7723, "mean": 0.70, "speed": 0.9}

    claims = [
        R.Claim("err", "doc.md", r"error is ([\d.]+) deg", "fake", "err"),
        R.Claim("mean", "doc.md", r"\(mean ([\d.]+)\)", "fake", "mean"),
        R.Claim("speed", "doc.md", r"runs at ([\d.]+) M", "fake", "speed", tolerance=0.4),
        R.Claim("gone", "doc.md", r"was ([\d.]+) s", "fake", "err"),
        R.Claim("slow", "doc.md", r"error is ([\d.]+) deg", "fake", "err", slow=True),
        R.Claim("long", "doc.md", r"error is ([\d.]+) deg", "fake", "err", long=True),
        R.Claim("data", "doc.md", r"error is ([\d.]+) deg", "fake", "err", needs="broad"),
        R.Claim("broken", "doc.md", r"error is ([\d.]+) deg", "boom", "err"),
    ]

    def boom():
        raise RuntimeError("no plant")

    results = R.check(claims, docs, {"fake": fake, "boom": boom}, data=docs / "none")
    status = {r.claim.name: r.status for r in results}
    assert status == {"err": "ok", "mean": "STALE", "speed": "ok", "gone": "MISSING",
                      "slow": "skipped", "long": "skipped", "data": "skipped",
                      "broken": "STALE"}
    assert calls == [1]  # one measurement shared by every claim that quotes it
    by = {r.claim.name: r for r in results}
    assert by["mean"].line == 3 and by["mean"].claimed == "0.68"
    assert by["mean"].measured == 0.70
    assert "RuntimeError: no plant" in by["broken"].note
    text = R.report(results)
    assert "doc.md:3" in text and "STALE" in text and "MISSING" in text
    assert R.check([claims[4]], docs, {"fake": fake}, slow=True)[0].status == "ok"
    # --slow does not imply --long: the as-published run stays out of the slow pass
    assert by["long"].note == "long: --long"
    assert R.check([claims[5]], docs, {"fake": fake}, slow=True)[0].status == "skipped"
    assert R.check([claims[5]], docs, {"fake": fake}, long=True)[0].status == "ok"


def test_a_claim_needing_several_data_files_runs_only_when_all_are_there(docs):
    (docs / "data" / "broad").mkdir(parents=True)
    (docs / "data" / "broad" / "a.hdf5").write_text("")

    def fake():
        return {"err": 5.7723}

    one = R.Claim("one", "doc.md", r"error is ([\d.]+) deg", "fake", "err", needs="broad/a.hdf5")
    both = R.Claim("both", "doc.md", r"error is ([\d.]+) deg", "fake", "err",
                   needs=("broad/a.hdf5", "broad/b.hdf5", "broad/c.hdf5"))
    results = R.check([one, both], docs, {"fake": fake}, data=docs / "data")
    assert [r.status for r in results] == ["ok", "skipped"]
    assert "no broad/b.hdf5 and 1 more" in results[1].note
    assert G.missing_data(both, docs / "data") == ["broad/b.hdf5", "broad/c.hdf5"]
    assert G.missing_data(both, None) == list(both.needs)
    (docs / "data" / "broad" / "b.hdf5").write_text("")
    (docs / "data" / "broad" / "c.hdf5").write_text("")
    assert R.check([both], docs, {"fake": fake}, data=docs / "data")[0].status == "ok"


def test_only_selects_by_name_row_and_prefix():
    claims = [R.Claim("a[0]", "f", "x", "m", "k"), R.Claim("a[1]", "f", "x", "m", "k"),
              R.Claim("ab", "f", "x", "m", "k"), R.Claim("b", "f", "x", "m", "k")]
    assert [c.name for c in R.select(claims, "a")] == ["a[0]", "a[1]"]
    assert [c.name for c in R.select(claims, "a*")] == ["a[0]", "a[1]", "ab"]
    assert [c.name for c in R.select(claims, "b, ab")] == ["ab", "b"]


def test_every_registered_claim_finds_its_number_and_its_measurement():
    """A document edited so that a claim no longer finds its number fails here (update the
    registry, then rerun python benchmarks/refresh_docs.py --only NAME)."""
    for c in R.CLAIMS:
        assert c.measure in R.MEASURES, c.name
        assert R.locate(c, ROOT) is not None, f"{c.name}: {c.pattern!r} in {c.file}"
    names = [c.name for c in R.CLAIMS]
    assert len(names) == len(set(names))


# --------------------------------------------------------------------------- coverage
import doc_figures as F  # noqa: E402
import doc_registry as G  # noqa: E402


@pytest.fixture
def figures_doc(tmp_path):
    (tmp_path / "docs").mkdir()
    (tmp_path / "README.md").write_text(
        "# Title (issue 19)\n\n"
        "The filter took 42.5 s on Python 3.11.7 (Tables 4.1/4.2 and\n"
        "4.8), `dualarc study --runs 20` ran 20 runs on a 2-core machine, dated 2024-01-31.\n"
        "\n"
        "    an indented code block 3.14 s\n"
        "\n"
        "```\n"
        "fenced 2.71 s\n"
        "```\n"
        "\n"
        "| case | error |\n"
        "|---|---|\n"
        "| calm | 17 |\n"
        "1. a list item of 0.25 deg at [a link](https://x.org/1.5) and 4x faster.\n")
    (tmp_path / "docs" / "a.md").write_text("A noise of 0.00387 g, measured 5.8 s.\n")
    return tmp_path


def test_a_figure_is_a_decimal_a_number_with_a_unit_or_a_table_cell_not_code_or_a_reference(
        figures_doc):
    got = [(f.file, f.line, f.text) for f in F.figures(figures_doc)]
    assert got == [("README.md", 3, "42.5"), ("README.md", 14, "17"), ("README.md", 15, "0.25"),
                   ("README.md", 15, "4"), ("docs/a.md", 1, "0.00387"), ("docs/a.md", 1, "5.8")]
    table = {f.text: f.table for f in F.figures(figures_doc)}
    assert table["17"] and not table["42.5"]


def test_the_audit_puts_each_figure_under_a_claim_an_entry_or_uncovered(figures_doc):
    claims = [G.Claim("t", "README.md", r"took ([\d.]+) s", "m", "k"),
              G.Claim("noise", "docs/a.md", r"noise of ([\d.]+) g", "m", "k")]
    entries = [G.Listed("docs/a.md", r"A noise of", "thesis", "the thesis's noise"),
               G.Listed("README.md", r"^\| case \|", "config", "the cases", by="table"),
               G.Listed("README.md", r"a list item", "not regenerated", "by hand",
                        numbers=r"0\.25"),
               G.Listed("README.md", r"no such text", "config", "stale entry")]
    a = G.audit(figures_doc, claims, entries)
    assert a.claims == {f: n for f, n in a.claims.items()} and sorted(a.claims.values()) == [
        "noise", "t"]
    assert {f.text: e.kind for f, e in a.listed.items()} == {"17": "config", "0.25":
                                                              "not regenerated", "5.8": "thesis"}
    assert [f.text for f in a.uncovered] == ["4"]  # 4x: not allowed through by numbers
    assert a.unused_entries == [entries[3]]
    text = G.coverage_report(a)
    assert "1 UNCOVERED" in text and "README.md:15  4" in text
    assert "not regenerated: README.md:15  [0.25]  by hand" in text
    assert "no such text" in text
    with pytest.raises(ValueError, match="kind must be one of"):
        G.Listed("README.md", "x", "measured", "?")


def test_every_figure_of_the_documents_is_claimed_or_listed_with_its_reason():
    """A number added to README.md or docs/*.md with neither a claim that re-measures it nor an
    entry in benchmarks/doc_listed.py (with its reason) fails here; so does an entry whose
    text changed (python benchmarks/refresh_docs.py --coverage lists both)."""
    a = G.audit(ROOT, R.CLAIMS, R.LISTED)
    assert not a.uncovered, G.coverage_report(a)
    assert not a.unused_entries, G.coverage_report(a)
    assert len(a.claims) > sum(e.kind == "not regenerated" for e in a.listed.values())


def test_a_range_end_agrees_when_one_measurement_is_inside_it_within_the_tolerance():
    assert R.agrees_bound("0.55", 0.40, 0.4, "low") and not R.agrees_bound("0.55", 0.30, 0.4,
                                                                           "low")
    assert R.agrees_bound("1.67", 2.2, 0.4, "high") and not R.agrees_bound("1.67", 2.4, 0.4,
                                                                           "high")
    assert not R.agrees_bound("1e-14", float("nan"), None, "high")
    assert R.agrees_bound("1e-14", 1.8e-15, None, "high")


def test_a_number_is_read_with_its_sign_its_separators_and_a_range_s_ends():
    got = [m.group() for m in G.NUMBER.finditer(
        "0.55-1.67 s, -0.28 [-0.30, +0.27], 10,000 runs, m/s^2, 60.18 (59.86..60.79), x.5")]
    assert got == ["0.55", "1.67", "-0.28", "-0.30", "+0.27", "10,000", "60.18", "59.86",
                   "60.79"]
    assert R.agrees("10,000", 10000.4, None)


def test_a_benchmark_table_is_compared_number_by_number_with_the_document_s(tmp_path):
    (tmp_path / "d.md").write_text(
        "| case | a | b |\n|---|---|---|\n| calm | 1.5 / 2.5 | 3 |\n| turbulent | 4.25 | 7 |\n"
        "\n| case | a |\n|---|---|\n| calm | 9.9 |\n")
    printed = ["| case | a | b |", "|---|---|---|", "| calm air | 1.52 / 2.47 | 3.6 |",
               "| turbulent | 4.25 | 7 |"]
    values = G.md_values(printed, label_map={"calm air": "calm"})
    assert values == {"calm#0": 1.52, "calm#1": 2.47, "calm#2": 3.6, "turbulent#0": 4.25,
                      "turbulent#1": 7.0}
    claims = G.table_claims("t", "d.md", "| case | a | b |", "m", tmp_path)
    assert [(c.name, R.locate(c, tmp_path)) for c in claims] == [
        ("t[calm][0]", (3, "1.5")), ("t[calm][1]", (3, "2.5")), ("t[calm][2]", (3, "3")),
        ("t[turbulent][0]", (4, "4.25")), ("t[turbulent][1]", (4, "7"))]
    status = [r.status for r in R.check(claims, tmp_path, {"m": lambda: values})]
    assert status == ["ok", "ok", "STALE", "ok", "ok"]  # 3 stands for 2.5-3.5; 3.6 measured


def test_a_listed_entry_can_cover_one_column_of_a_table_only(tmp_path):
    (tmp_path / "docs").mkdir()
    (tmp_path / "README.md").write_text(
        "| fault | threshold | result |\n|---|---|---|\n| spike \\| jump | 3 rad/s | 5.6 deg |\n")
    figs = {f.text: f for f in F.figures(tmp_path)}
    assert G.cell_of(figs["3"]) == 1 and G.cell_of(figs["5.6"]) == 2
    entry = G.Listed("README.md", r"^\| fault \|", "config", "thresholds", by="table", column=1)
    a = G.audit(tmp_path, [], [entry])
    assert [f.text for f in a.listed] == ["3"] and [f.text for f in a.uncovered] == ["5.6"]
