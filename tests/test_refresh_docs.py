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
        R.Claim("data", "doc.md", r"error is ([\d.]+) deg", "fake", "err", needs="broad"),
        R.Claim("broken", "doc.md", r"error is ([\d.]+) deg", "boom", "err"),
    ]

    def boom():
        raise RuntimeError("no plant")

    results = R.check(claims, docs, {"fake": fake, "boom": boom}, data=docs / "none")
    status = {r.claim.name: r.status for r in results}
    assert status == {"err": "ok", "mean": "STALE", "speed": "ok", "gone": "MISSING",
                      "slow": "skipped", "data": "skipped", "broken": "STALE"}
    assert calls == [1]  # one measurement shared by every claim that quotes it
    by = {r.claim.name: r for r in results}
    assert by["mean"].line == 3 and by["mean"].claimed == "0.68"
    assert by["mean"].measured == 0.70
    assert "RuntimeError: no plant" in by["broken"].note
    text = R.report(results)
    assert "doc.md:3" in text and "STALE" in text and "MISSING" in text
    assert R.check([claims[4]], docs, {"fake": fake}, slow=True)[0].status == "ok"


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
