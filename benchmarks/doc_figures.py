"""The figures of README.md and docs/*.md: every number a reader could take for a measurement,
found in the text, so that ``python benchmarks/refresh_docs.py --coverage`` can say which of
them no claim re-measures.

What counts as a **figure** (:func:`figures`):

* a number in the prose or in a table, not in code: fenced and indented code blocks, inline
  code spans, link targets, URLs and HTML comments are commands, identifiers and code, and are
  skipped;
* that is not a **reference** (the number after ``Table``, ``Section``, ``Eq``, ``Figure``,
  ``Chapter``, ``Appendix``, ``issue``, ``Phase``, ``page``, ``step``, ``commit``, and every
  number chained to it: ``Tables 4.1/4.2``, ``Tables 4.5, 4.6, 4.27 and 4.33``), a
  **version** (after a software name: ``Python 3.11.7``, ``numba 0.68``; or three dotted
  parts), a **date** (``2024-01-31``), a list marker (``1.`` opening a line) or part of a
  compound word (``2-core``, ``60-deg turn``, ``12-state``, ``6-DOF``: a number joined to
  the word after it names a configuration);
* and that is a decimal (a point or an exponent), or carries a unit (``s``, ``%``, ``deg``,
  ``Hz``, ``MB``, ``x`` ...: :data:`UNITS`), or stands in a data row of a Markdown table.

An integer in the prose without a unit (``20 runs``, ``13 accelerometers``, ``3 switches``)
counts things the text sets or names, and is not a figure.  A figure is then either
re-measured by a claim of ``refresh_docs.CLAIMS``, or listed in
``refresh_docs.COVERAGE`` with a reason: asserted by a named test, not a measurement (a value
quoted from the thesis, a configuration constant, an example), or a measurement that no
command regenerates (an earlier commit's, a check made by hand).
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

__all__ = ["DOCUMENTS", "UNITS", "Figure", "documents", "figures", "masked", "masked_lines"]

#: The documents whose figures are audited (relative to the repository root; globbed).
DOCUMENTS = ("README.md", "docs/*.md")

#: A number: not a digit of a word, an exponent (``m/s^2``) or a name (``SHA-256``); the end of
#: a range ``a..b`` is one.
NUMBER = re.compile(r"(?<![\w\\/#$^])(?<![^.]\.)(?<![A-Za-z]-)(?:\d{1,3}(?:,\d{3})+|\d+)(?:\.\d+)?"
                    r"(?:[eE][-+]?\d+)?(?![\dA-Za-wyz_]|x\w|\.\d)")
#: Units that make a number a figure (what follows it, after an optional space).
UNITS = (
    r"%", r"x\b", r"times\b", r"s\b", r"ms\b", r"us\b", r"µs\b", r"ns\b", r"min\b", r"h\b",
    r"hr\b", r"hours?\b", r"minutes?\b", r"seconds?\b", r"days?\b", r"deg\b", r"degrees?\b",
    r"°", r"rad\b", r"mrad\b", r"m\b", r"cm\b", r"mm\b", r"km\b", r"in\b", r"ft\b", r"kt\b",
    r"g\b", r"mg\b", r"Hz\b", r"kHz\b", r"B\b", r"bytes?\b", r"kB\b", r"KB\b", r"MB\b",
    r"GB\b", r"KiB\b", r"MiB\b", r"GiB\b", r"M\b", r"k\b", r"samples?/s\b", r"runs?/s\b",
    r"sigma\b", r"dB\b", r"N\b", r"kg\b", r"Pa\b", r"K\b",
)
_UNIT = re.compile(r"\s?(?:" + "|".join(UNITS) + r")")
_REF_WORDS = (r"[Tt]ables?", r"Sections?", r"Sec\.", r"§", r"Eqs?\.?", r"[Ee]quations?",
              r"Figures?", r"Figs?\.", r"Chapters?", r"Appendix", r"Appendices", r"[Ii]ssues?",
              r"Phases?", r"phases?", r"[Pp]ages?", r"pp?\.", r"[Ss]teps?", r"[Cc]ommits?",
              r"PR", r"#", r"[Ff]ootnotes?", r"[Ll]ines?", r"[Ss]tud(?:y|ies)\s+[A-C](?:-[A-C])?")
_CHAIN = r"\s*\(?\d+(?:\.\d+)*[a-z]?\)?(?:\s*(?:,|/|-|--|–|and|or|to|&)\s*\(?\d+(?:\.\d+)*" \
         r"[a-z]?\)?)*"
_REFERENCE = re.compile(r"(?<!\w)(?:" + "|".join(_REF_WORDS) + r")" + _CHAIN)
_SOFTWARE = (r"Python", r"numpy", r"numba", r"scipy", r"pyarrow", r"dask", r"distributed",
             r"JSBSim", r"jsbsim", r"ahrs", r"vqf", r"VQF", r"imufusion", r"pandas", r"h5py",
             r"pyulog", r"pymavlink", r"rosbags", r"matplotlib", r"pytest", r"Linux", r"ROS",
             r"ROS 2", r"HDF5", r"version", r"v", r"dualarc", r"llvmlite", r"threadpoolctl",
             r"Ubuntu", r"Debian", r"glibc", r"GCC", r"gcc", r"OpenBLAS", r"CC BY", r"CC0")
_VERSION = re.compile(r"(?<!\w)(?:" + "|".join(_SOFTWARE) + r")\s?\d+(?:\.\d+)*(?:\+|\.x)?"
                      r"|(?<![\w.])\d+\.\d+\.\d+(?:\.\d+)?(?![\w.])")
_DATE = re.compile(r"(?<!\d)\d{4}-\d{2}-\d{2}(?!\d)")
_LIST_MARKER = re.compile(r"^\s*(?:\*\*)?\d+[.)](?=\s|\*\*)", flags=re.M)
_COMPOUND = re.compile(r"-[A-Za-z]")


@dataclass(frozen=True)
class Figure:
    """One figure: where (``file`` relative to the root, 1-based ``line``, 0-based ``col`` of
    its first character in the line), the number as printed, and its line's text."""

    file: str
    line: int
    col: int
    text: str
    context: str
    table: bool

    def where(self) -> str:
        return f"{self.file}:{self.line}"


def documents(root: Path) -> list[Path]:
    """The audited documents, sorted (README first)."""
    out: list[Path] = []
    for pattern in DOCUMENTS:
        out += sorted(root.glob(pattern))
    return out


def _blank(text: str, start: int, end: int) -> str:
    """``text`` with ``[start, end)`` blanked, its line breaks kept (offsets stay)."""
    return text[:start] + re.sub(r"[^\n]", " ", text[start:end]) + text[end:]


def _code_lines(lines: list[str]) -> set[int]:
    """The 0-based indices of the lines of fenced code blocks (fences included) and of
    indented code blocks (4 spaces after a blank line that does not continue a list)."""
    out: set[int] = set()
    fence: str | None = None
    in_list = indented = False
    prev_blank = True
    for i, line in enumerate(lines):
        stripped = line.lstrip()
        if fence is not None:
            out.add(i)
            fence = None if stripped.startswith(fence) else fence
            continue
        if stripped.startswith(("```", "~~~")):
            fence = stripped[:3]
            out.add(i)
            continue
        blank = not stripped
        lead = len(line) - len(stripped)
        if not blank and lead < 2:
            in_list = bool(re.match(r"(?:[*+-]|\d+[.)])\s", stripped))
        indented = lead >= 4 and not blank and (indented or (prev_blank and not in_list))
        if indented:
            out.add(i)
        prev_blank = blank
    return out


def masked(text: str) -> str:
    """The text with what is not prose blanked, offsets and line breaks kept: code blocks,
    inline code spans (across line breaks too), link targets, URLs, HTML comments and tags."""
    lines = text.split("\n")
    code = _code_lines(lines)
    out = "\n".join(" " * len(line) if i in code else line for i, line in enumerate(lines))
    for pattern, keep in ((r"`[^`]*`", 0), (r"\]\([^)]*\)", 1), (r"<!--.*?-->", 0),
                          (r"https?://\S+", 0), (r"doi:\S+", 0), (r"<[^>\s]+>", 0)):
        for m in reversed(list(re.finditer(pattern, out, flags=re.S))):
            out = _blank(out, m.start() + keep, m.end())
    return out


def masked_lines(text: str) -> Iterator[tuple[int, str, str]]:
    """``(line number, original line, masked line)`` of every line with prose left."""
    for i, (line, mline) in enumerate(zip(text.split("\n"), masked(text).split("\n"),
                                          strict=True), start=1):
        if mline.strip():
            yield i, line, mline


def _exempt_spans(text: str) -> list[tuple[int, int]]:
    """Offsets, in the masked text, of references, versions, dates and list markers."""
    spans = []
    for pattern in (_REFERENCE, _VERSION, _DATE, _LIST_MARKER):
        spans += [(m.start(), m.end()) for m in pattern.finditer(text)]
    return spans


def _is_table_row(masked: str) -> bool:
    s = masked.strip()
    return s.startswith("|") and not re.fullmatch(r"\|[\s:|-]*\|?", s)


def _table_rows(text: str) -> set[int]:
    """The line numbers of the data rows of the Markdown tables (not the header rows)."""
    out: set[int] = set()
    lines = text.split("\n")
    for i, line in enumerate(lines):
        if re.fullmatch(r"\s*\|[\s:|-]+\|?\s*", line) and i > 0:
            j = i + 1
            while j < len(lines) and lines[j].lstrip().startswith("|"):
                out.add(j + 1)
                j += 1
    return out


def figures(root: Path) -> list[Figure]:
    """Every figure of the audited documents (see the module docstring), in reading order."""
    out: list[Figure] = []
    for path in documents(root):
        rel = path.relative_to(root).as_posix()
        text = path.read_text(encoding="utf-8")
        mtext = masked(text)
        spans = _exempt_spans(mtext)
        rows = _table_rows(text)
        lines = text.split("\n")
        starts = [0]
        for line in lines:
            starts.append(starts[-1] + len(line) + 1)
        for m in NUMBER.finditer(mtext):
            a, b = m.span()
            if any(s <= a and b <= e for s, e in spans) or _COMPOUND.match(mtext, b):
                continue
            n = mtext.count("\n", 0, a)  # 0-based line
            table = (n + 1) in rows and _is_table_row(mtext[starts[n]:starts[n + 1] - 1])
            decimal = "." in m.group() or "e" in m.group().lower()
            if decimal or table or _UNIT.match(mtext, b):
                out.append(Figure(rel, n + 1, a - starts[n], m.group(), lines[n], table))
    return out
