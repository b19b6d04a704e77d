"""The registry types of ``benchmarks/refresh_docs.py``: a :class:`Claim` (a figure and the
measurement that regenerates it), a :class:`Listed` entry (figures no claim re-measures, with
the reason), and the coverage audit that puts every figure of the documents
(:mod:`doc_figures`) in one of them.

A :class:`Listed` entry names a scope of a document (``by="line"``: the lines its regular
expression matches; ``"section"``: everything under the heading it matches, down to the next
heading of the same or a higher level; ``"table"``: the data rows of the table whose header
row it matches; ``"file"``: the whole document), optionally only the figures matching
``numbers`` (as printed), and a ``kind`` of :data:`KINDS`.
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from doc_figures import Figure, figures

__all__ = ["KINDS", "NUMBER", "Audit", "Claim", "Listed", "audit", "coverage_report", "locate_at",
           "md_values", "missing_data", "not_regenerated", "row_claims", "table_claims"]

#: A number as a claim reads it: a sign (not after a digit: ``0.55-1.67`` is a range), thousands
#: separators, a point, an exponent; not a digit of a word or of an exponent (``m/s^2``); the
#: end of a range ``a..b`` is a number.
NUMBER = re.compile(r"(?:(?<![\w^.)\]])[-+]|(?<=\.\.)[-+])?(?<![\w^])(?<![^.]\.)"
                    r"(?:\d{1,3}(?:,\d{3})+(?!\d)|\d+)"
                    r"(?:\.\d+)?(?:[eE][-+]?\d+)?")

#: What a listed figure is, and what the coverage report says of it.
KINDS: dict[str, str] = {
    "thesis": "not a measurement: the thesis's published value, quoted",
    "config": "not a measurement: a configuration value, input, threshold or design constant",
    "example": "not a measurement: an example (an input shown, a message's wording)",
    "definition": "not a measurement: a physical constant, a definition or arithmetic",
    "reference": "not a measurement: a table, equation or section number",
    "tested": "asserted by a named test (the test suite regenerates it)",
    "not compared": "a measurement that the command named in the reason regenerates, which "
                    "no claim compares yet (too long for the slow pass, or its output not "
                    "parsed)",
    "not regenerated": "a measurement that no command regenerates",
}


@dataclass(frozen=True)
class Claim:
    """One number a document states, and where its measurement comes from."""

    name: str
    file: str  # relative to the repository root
    pattern: str  # finds the number: its first group, or the nth number after the match
    measure: str  # a key of the measures mapping
    key: str  # which value of that measurement
    nth: int | None = None
    tolerance: float | None = None  # relative; None: equal at the printed precision
    slow: bool = False
    #: measured only under ``refresh_docs.py --long`` (the as-published run's experiments:
    #: ``dualarc study --as-published`` in full, tens of minutes; kept out of ``--slow``)
    long: bool = False
    #: a file under the shared data folder, or several (all must be there)
    needs: str | tuple[str, ...] | None = None
    #: ``"low"`` / ``"high"``: the claimed number is one end of a range over several runs
    #: (``0.55-1.67 s``); one measurement agrees when it is not below the low end (above the
    #: high end) by more than ``tolerance``
    bound: str | None = None


def missing_data(claim: Claim, data: Path | None) -> list[str]:
    """The files of ``claim.needs`` (relative to the shared data folder ``data``) that are not
    there (all of them when ``data`` is ``None``)."""
    needs = (claim.needs,) if isinstance(claim.needs, str) else (claim.needs or ())
    return [n for n in needs if data is None or not (data / n).exists()]


@dataclass(frozen=True)
class Listed:
    """Figures of a document that no claim re-measures, and why (see the module doc)."""

    file: str
    scope: str
    kind: str
    reason: str
    by: str = "line"
    numbers: str | None = None
    #: only the figures in this cell of a table row (0: the row's label cell)
    column: int | None = None

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"Listed {self.file} {self.scope!r}: kind must be one of "
                             f"{sorted(KINDS)}; got {self.kind!r}")
        if self.by not in ("line", "section", "table", "file"):
            raise ValueError(f"Listed {self.file} {self.scope!r}: by must be line, section, "
                             f"table or file; got {self.by!r}")


def locate_at(claim: Claim, root: Path) -> tuple[int, int, str] | None:
    """``(line number, column, number as printed)`` of a claim in its file, or ``None``."""
    path = root / claim.file
    if not path.is_file():
        return None
    text = path.read_text(encoding="utf-8")
    m = re.search(claim.pattern, text, flags=re.M)
    if m is None:
        return None
    if claim.nth is None:
        if m.lastindex is None:
            return None
        value, at = m.group(1), m.start(1)
    else:
        end = text.find("\n", m.end())
        numbers = list(NUMBER.finditer(text, m.end(), len(text) if end < 0 else end))
        if claim.nth >= len(numbers):
            return None
        value, at = numbers[claim.nth].group(0), numbers[claim.nth].start()
    line_start = text.rfind("\n", 0, at) + 1
    return text.count("\n", 0, at) + 1, at - line_start, value


def row_claims(name: str, file: str, label: str, measure: str, keys: list[str], **kw: Any
               ) -> list[Claim]:
    """A claim per number of a Markdown table row (the numbers after ``label``, in order;
    ``keys[i]`` the measured value of the i-th, ``""`` for a number not claimed here)."""
    pattern = r"^\| " + re.escape(label) + r"[^|]*\|"
    return [Claim(f"{name}[{i}]", file, pattern, measure, k, nth=i, **kw)
            for i, k in enumerate(keys) if k]


def md_values(lines: Iterable[str], label_map: dict[str, str] | None = None
              ) -> dict[str, float]:
    """The numbers of Markdown table rows (a benchmark's printed table), keyed
    ``"<row label>#<i>"``: the i-th number after the row's first cell, read as
    :data:`NUMBER` reads a claimed one; ``label_map`` renames row labels."""
    out: dict[str, float] = {}
    for line in lines:
        cells = line.strip().split("|")
        if len(cells) < 3 or not line.strip().startswith("|") or set(line) <= set("|-: \n"):
            continue
        label = cells[1].strip()
        label = (label_map or {}).get(label, label)
        rest = "|".join(cells[2:])
        for i, m in enumerate(NUMBER.finditer(rest)):
            out[f"{label}#{i}"] = float(m.group().replace(",", ""))
    return out


def table_claims(name: str, file: str, header: str, measure: str, root: Path, *,
                 rows: Iterable[str] | None = None, label_map: dict[str, str] | None = None,
                 **kw: Any) -> list[Claim]:
    """A claim per number of every data row (or of ``rows``, by label) of the table of
    ``file`` whose header row is ``header`` (the line, literal): the i-th number after the
    row's label cell, measured as ``"<label>#<i>"`` of ``measure`` (:func:`md_values` of the
    benchmark's own table; ``label_map`` maps the document's labels to the benchmark's)."""
    lines = (root / file).read_text(encoding="utf-8").split("\n")
    at = lines.index(header)
    out = []
    for line in lines[at + 2:]:
        if not line.lstrip().startswith("|"):
            break
        label = line.split("|")[1].strip()
        if rows is not None and label not in rows:
            continue
        pattern = (re.escape(header) + r"\n(?:[^\n]*\n)*?\| " + re.escape(label)
                   + r"\s*\|")
        rest = "|".join(line.split("|")[2:])
        key = (label_map or {}).get(label, label)
        out += [Claim(f"{name}[{label}][{i}]", file, pattern, measure, f"{key}#{i}", nth=i,
                      **kw) for i, _ in enumerate(NUMBER.finditer(rest))]
    return out


def cell_of(f: Figure) -> int:
    """The 0-based cell of a table row that a figure stands in (``|`` separators before it,
    escaped ``\\|`` not counted)."""
    before = f.context[:f.col].replace("\\|", "")
    return before.lstrip().count("|") - 1


def _heading_level(line: str) -> int:
    m = re.match(r"(#+) ", line)
    return len(m.group(1)) if m else 0


def _scope_lines(entry: Listed, lines: list[str]) -> set[int]:
    """The 1-based line numbers an entry covers."""
    rx = re.compile(entry.scope)
    if entry.by == "file":
        return set(range(1, len(lines) + 1))
    if entry.by == "line":  # matched against the line without its indentation
        return {i + 1 for i, line in enumerate(lines) if rx.search(line.lstrip())}
    out: set[int] = set()
    for i, line in enumerate(lines):
        if entry.by == "section" and _heading_level(line) and rx.search(line):
            level = _heading_level(line)
            j = i + 1
            while j < len(lines) and not 0 < _heading_level(lines[j]) <= level:
                j += 1
            out.update(range(i + 1, j + 1))
        if entry.by == "table" and line.lstrip().startswith("|") and rx.search(line.lstrip()):
            j = i + 1
            while j < len(lines) and lines[j].lstrip().startswith("|"):
                out.add(j + 1)
                j += 1
    return out


@dataclass
class Audit:
    """Every figure with what covers it: ``claims`` (name per figure), ``listed`` (the entry
    per figure), ``uncovered``; ``unused_entries`` lists the entries that cover no figure and
    ``unplaced_claims`` the claims that land on no figure."""

    figures: list[Figure]
    claims: dict[Figure, str] = field(default_factory=dict)
    listed: dict[Figure, Listed] = field(default_factory=dict)
    uncovered: list[Figure] = field(default_factory=list)
    unused_entries: list[Listed] = field(default_factory=list)
    unplaced_claims: list[str] = field(default_factory=list)


def _claim_positions(claims: Iterable[Claim], root: Path) -> dict[tuple[str, int, int], str]:
    out: dict[tuple[str, int, int], str] = {}
    for c in claims:
        where = locate_at(c, root)
        if where is None:
            continue
        line, col, value = where
        col += len(value) - len(value.lstrip("+-"))  # a figure starts at its first digit
        out[(c.file, line, col)] = c.name
    return out


def audit(root: Path, claims: Iterable[Claim], entries: Iterable[Listed]) -> Audit:
    """Put every figure of the documents under its claim, its listed entry (the first that
    covers it), or among the uncovered."""
    figs = figures(root)
    result = Audit(figs)
    positions = _claim_positions(claims, root)
    placed = set()
    entries = list(entries)
    scopes: dict[int, set[int]] = {}
    texts: dict[str, list[str]] = {}
    used = [False] * len(entries)
    for f in figs:
        name = positions.get((f.file, f.line, f.col))
        if name is not None:
            result.claims[f] = name
            placed.add(name)
            continue
        lines = texts.setdefault(f.file, (root / f.file).read_text(encoding="utf-8")
                                 .split("\n"))
        for k, e in enumerate(entries):
            if e.file != f.file:
                continue
            if k not in scopes:
                scopes[k] = _scope_lines(e, lines)
            if f.line in scopes[k] and (e.numbers is None
                                        or re.fullmatch(e.numbers, f.text)) and (
                    e.column is None or cell_of(f) == e.column):
                result.listed[f] = e
                used[k] = True
                break
        else:
            result.uncovered.append(f)
    result.unused_entries = [e for e, u in zip(entries, used, strict=True) if not u]
    result.unplaced_claims = sorted(set(positions.values()) - placed)
    return result


def _group(items: list[tuple[Figure, Any]]) -> list[tuple[str, list[Figure], Any]]:
    """Figures grouped by file and by what covers them, in reading order."""
    out: list[tuple[str, list[Figure], Any]] = []
    for f, what in items:
        if out and out[-1][0] == f.file and out[-1][2] is what:
            out[-1][1].append(f)
        else:
            out.append((f.file, [f], what))
    return out


def _lines(figs: list[Figure]) -> str:
    lines = sorted({f.line for f in figs})
    return ",".join(str(n) for n in lines[:6]) + (",..." if len(lines) > 6 else "")


def not_regenerated(result: Audit) -> list[str]:
    """One line per listed entry of kind ``not regenerated`` or ``not compared``: where, the
    figures, why."""
    items = [(f, e) for f, e in result.listed.items()
             if e.kind in ("not regenerated", "not compared")]
    return [f"  {e.kind}: {file}:{_lines(figs)}  "
            f"[{', '.join(f.text for f in figs[:8])}{', ...' if len(figs) > 8 else ''}]  "
            f"{e.reason}" for file, figs, e in _group(items)]


def coverage_report(result: Audit, *, verbose: bool = False) -> str:
    """The ``--coverage`` report: counts, every uncovered figure, every figure not regenerated
    (grouped by entry), the entries that cover nothing; ``verbose``: every listed figure."""
    kinds: dict[str, int] = {}
    for e in result.listed.values():
        kinds[e.kind] = kinds.get(e.kind, 0) + 1
    out = [f"{len(result.figures)} figures in README.md and docs/*.md: "
           f"{len(result.claims)} claimed (re-measured by refresh_docs.py), "
           + ", ".join(f"{kinds.get(k, 0)} {k}" for k in KINDS)
           + f", {len(result.uncovered)} UNCOVERED"]
    if result.uncovered:
        out.append("\nUNCOVERED: measured figures that no claim covers and no entry lists "
                   "(add a claim to refresh_docs.py / doc_claims.py, or an entry to "
                   "doc_listed.py):")
        out += [f"  {f.where()}  {f.text}  | {f.context.strip()[:120]}"
                for f in result.uncovered]
    if result.unused_entries:
        out.append("\nentries of doc_listed.py that cover no figure (their text changed):")
        out += [f"  {e.file}: {e.scope!r} ({e.kind})" for e in result.unused_entries]
    nr = not_regenerated(result)
    if nr:
        out.append(f"\nnot regenerated ({kinds.get('not regenerated', 0)} figures) and not "
                   f"compared ({kinds.get('not compared', 0)} figures):")
        out += nr
    if verbose:
        out.append("\nlisted, not re-measured:")
        items = [(f, e) for f, e in result.listed.items()
                 if e.kind not in ("not regenerated", "not compared")]
        out += [f"  {e.kind}: {file}:{_lines(figs)}  [{', '.join(f.text for f in figs[:8])}"
                f"{', ...' if len(figs) > 8 else ''}]  {e.reason}"
                for file, figs, e in _group(items)]
    return "\n".join(out)
