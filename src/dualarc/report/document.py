"""The report's document model: the blocks, table cells and number format both renderers read.

The report (:mod:`dualarc.report.render`) is built once as a list of blocks
(:mod:`dualarc.report.sections`), then rendered to HTML and to Markdown, so both documents
carry the same content.  A block is a tuple whose first item names its kind:

``("h", level, text, anchor)``
    a heading.
``("p", inline)``
    a paragraph (``inline``: a list of :data:`Inline`).
``("ul", [inline, ...])``
    a bullet list.
``("box", anchor, heading, [inline, ...], cls)``
    a framed section (``cls``: ``"statement"``, the default, or ``"warn"``).
``("table", Table)``
    a table.
``("figure", figure, rel)``
    a figure (anything with a ``title``) and the relative path of its PNG file.
``("pre", text)``
    a code block.
``("open", anchor, cls)`` ... ``("close",)``
    a framed group of the blocks between them (HTML only; e.g. the scorecard).

Numbers are printed by :func:`format_number` (4 significant digits, scientific for tiny or
huge values).  Every row fed by the truth (``truth_fed`` or a label containing
``TRUTH-FED``) carries a TRUTH-FED badge.  Every value with a thesis value beside it carries
its ratio ours / thesis (:func:`ratio_cell`, :func:`ratio_tag`) with a small badge: within a
factor 1.5 of 1, outside it, or both values at round-off.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from typing import Any

from ..provenance import TRUTH_FED
from ..studies.tables import FACTOR, ratio, row_match

__all__ = ["MATCH_TEXT", "NOT_TRUTH_FED", "STAT_SHORT", "TRUTH_FED", "Cell", "Inline",
           "SectionFigure", "Table", "fed_cell", "format_number", "is_truth_fed", "num_cell",
           "ratio_cell", "ratio_tag", "slug", "yes_no"]

NOT_TRUTH_FED = "no"

#: Short display names of the statistics.
STAT_SHORT = {"max_abs": "max", "mean_abs": "mean", "rmse": "rmse"}


def format_number(x: Any) -> str:
    """A number as printed in the report: 4 significant digits; scientific below 1e-3 and
    from 1e6 (e.g. ``2.8e-14``); integers as integers; NaN/None as an em dash."""
    if x is None:
        return "—"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, int) or (hasattr(x, "dtype") and getattr(x.dtype, "kind", "") in "iu"):
        return str(int(x))
    try:
        v = float(x)
    except (TypeError, ValueError):
        return str(x)
    if math.isnan(v):
        return "—"
    if math.isinf(v):
        return "∞" if v > 0 else "-∞"
    if v == 0:
        return "0"
    if 1e-3 <= abs(v) < 1e6:
        s = f"{v:.4g}"
        return f"{v:.0f}" if "e" in s else s
    return f"{v:.4g}"


def is_truth_fed(row: dict[str, Any]) -> bool:
    """True for a row computed with the truth as an input (``truth_fed`` or the label)."""
    return bool(row.get("truth_fed")) or TRUTH_FED in str(row.get("label", ""))


def yes_no(turb: Any) -> str:
    """A turbulence setting as shown: a string as it is, otherwise ``yes`` or ``no``."""
    if isinstance(turb, str):
        return turb
    return "yes" if turb else "no"


def slug(text: str) -> str:
    """An anchor made of ``text``: lower case, runs of other characters as one ``-``."""
    return re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-") or "x"


@dataclass
class Cell:
    """A table cell: its text, CSS class, tooltip, whether it shows as a badge, and a small
    tag after the text (``tag``, styled by ``tag_cls``: e.g. a ratio's "within 1.5") and a
    link target (``href``)."""

    text: str
    cls: str = ""
    title: str = ""
    badge: bool = False
    tag: str = ""
    tag_cls: str = ""
    href: str = ""  # the text as a link (e.g. ``#h-4-8``)


@dataclass
class Table:
    """A table of the report: header, rows of cells, per-row class and estimator key, column
    groups (HTML), the CSV files it links and its notes."""

    anchor: str
    header: list[str]
    rows: list[list[Cell]]
    row_cls: list[str] = field(default_factory=list)
    row_key: list[str] = field(default_factory=list)
    groups: list[tuple[str, int]] | None = None
    subheader: list[str] | None = None  # short column names under ``groups`` (HTML)
    files: list[tuple[str, str]] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)


@dataclass
class SectionFigure:
    """A figure of a section given as markdown: only its title (the PNG is linked)."""

    title: str


#: Inline content: a plain string, ("code", s), ("b", s) or ("a", text, href).
Inline = str | tuple[str, str] | tuple[str, str, str]


def num_cell(x: Any, title: str = "") -> Cell:
    """A numeric cell (right-aligned), printed by :func:`format_number`."""
    return Cell(format_number(x), "num", title)


#: The badge of a row's :func:`~dualarc.studies.tables.row_match`.
MATCH_TEXT = {"within": f"within {FACTOR:g}", "outside": f"outside {FACTOR:g}",
              "round-off": "round-off"}
_MATCH_TITLE = {"within": f"ours / thesis within a factor {FACTOR:g} of 1",
                "outside": f"ours / thesis more than a factor {FACTOR:g} from 1",
                "round-off": "both values at round-off (exactly zero error): they agree "
                             "whatever their ratio"}


def ratio_cell(ours: Any, thesis: Any) -> Cell:
    """The Ours / thesis cell: the ratio (an em dash where there is none) and its badge."""
    match = row_match(ours, thesis)
    cell = num_cell(ratio(ours, thesis))
    if match is not None:
        cell.tag, cell.tag_cls, cell.title = MATCH_TEXT[match], f"m-{match}", _MATCH_TITLE[match]
    return cell


def ratio_tag(cell: Cell, ours: Any, thesis: Any) -> Cell:
    """``cell`` (a value of ours) with its ratio to the thesis as a tag (e.g. ``0.95×
    thesis``), where the thesis has a value; ``cell`` unchanged otherwise."""
    match = row_match(ours, thesis)
    if match is not None:
        cell.tag = f"{format_number(ratio(ours, thesis))}× thesis"
        cell.tag_cls = f"m-{match}"
    return cell


def fed_cell(fed: bool) -> Cell:
    """The Truth-fed? cell: the TRUTH-FED badge, or ``no``."""
    return Cell(TRUTH_FED, "fed", badge=True) if fed else Cell(NOT_TRUTH_FED, "fed")
