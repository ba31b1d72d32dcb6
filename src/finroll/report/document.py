"""A small report document: headings, paragraphs, tables and figures, as Markdown and HTML.

One structure renders to both formats so the two never disagree. The HTML comes from a Jinja2
template (shipped in ``finroll/report/templates``) with autoescaping, so any text (a controller
named
``<script>`` by a plugin) shows as text; it is self-contained (figures embedded), opens with a
table of contents, and puts every table in a box that scrolls sideways on its own, so a wide
table never makes the page scroll. Tables take two-level headers (``(group, title)`` pairs)
and a number format per column. Figures are PNG (default) or SVG (``figure_format``).

:meth:`Document.write` writes the whole report into a staging folder and swaps it in with one
rename, so an interrupted run never leaves a half-written file, a mixture of two reports, or
files of an earlier report.
"""

from __future__ import annotations

import base64
import functools
import io
import re
from collections.abc import Collection, Sequence
from dataclasses import dataclass, field
from pathlib import Path, PurePath
from typing import Any, ClassVar, Literal

from matplotlib.figure import Figure

from finroll.folders import write_folder
from finroll.report.cells import format_column, is_number

__all__ = ["Bullets", "Document", "FigureRef", "Heading", "Paragraph", "Table"]

FigureFormat = Literal["png", "svg"]
_MIME = {"png": "image/png", "svg": "image/svg+xml"}
#: PNG resolution [dots per inch]: a 9 in wide figure is 990 px, the page's text width.
_DPI = 110


@dataclass(frozen=True)
class Heading:
    """A section heading; ``anchor`` is its id in the HTML and its Markdown link target."""

    level: int
    text: str
    anchor: str
    kind: ClassVar[str] = "heading"


@dataclass(frozen=True)
class Paragraph:
    """A paragraph of plain text."""

    text: str
    kind: ClassVar[str] = "paragraph"


@dataclass(frozen=True)
class Bullets:
    """A bulleted list of plain text items."""

    items: tuple[str, ...]
    kind: ClassVar[str] = "bullets"


@dataclass(frozen=True)
class FigureRef:
    """A figure: its file ``name`` among the document's files, caption and MIME type."""

    name: str
    caption: str
    mime: str
    kind: ClassVar[str] = "figure"


@dataclass(frozen=True)
class Table:
    """A table with its cells already formatted.

    ``groups`` holds one group title per column ("" for none): consecutive columns with the
    same nonempty group share one heading above theirs.
    """

    titles: list[str]
    groups: list[str]
    rows: list[list[str]]
    numeric: list[bool]
    html_id: str = ""
    kind: ClassVar[str] = "table"

    @property
    def has_groups(self) -> bool:
        """True when some column has a group heading (the header then has two rows)."""
        return any(self.groups)

    def group_spans(self) -> list[tuple[str, int, int]]:
        """(group, first column, column count) for each run of equal groups, left to right."""
        spans: list[tuple[str, int, int]] = []
        for i, group in enumerate(self.groups):
            if spans and group and spans[-1][0] == group:
                spans[-1] = (group, spans[-1][1], spans[-1][2] + 1)
            else:
                spans.append((group, i, 1))
        return spans

    def flat_titles(self) -> list[str]:
        """Column titles with their group in front ("paper-printed / max roll [deg]")."""
        return [f"{g} / {t}" if g else t for g, t in zip(self.groups, self.titles, strict=True)]

    def cell_class(self, column: int) -> str:
        """HTML class of a column's cells: ``stub`` (the first, kept in view), ``num``."""
        return " ".join(
            name for name, on in (("stub", column == 0), ("num", self.numeric[column])) if on
        )


def _anchor(text: str, used: set[str]) -> str:
    """A GitHub-style anchor (lower case, punctuation dropped, spaces as hyphens), unique."""
    base = re.sub(r"[^\w\- ]", "", text.strip().lower()).replace(" ", "-") or "section"
    anchor, n = base, 0
    while anchor in used:
        n += 1
        anchor = f"{base}-{n}"
    used.add(anchor)
    return anchor


_RAW_HTML = re.compile(r"<(?=[A-Za-z/!?])")


def _md_text(text: str) -> str:
    """Text that a Markdown renderer shows as written (no raw HTML tags)."""
    return _RAW_HTML.sub(r"\\<", text)


def _md_cell(text: str) -> str:
    return _md_text(text).replace("|", r"\|").replace("\n", " ")


@dataclass
class Document:
    """An ordered list of blocks plus the files (figures, data) that go with them.

    Parameters
    ----------
    title : str
        The page title (level-1 heading).
    figure_format : {"png", "svg"}
        Format of the figure files and of the figures embedded in the HTML.
    """

    title: str
    blocks: list[Heading | Paragraph | Bullets | Table | FigureRef] = field(default_factory=list)
    files: dict[str, bytes] = field(default_factory=dict)
    figure_format: FigureFormat = "png"
    lead: list[str] = field(default_factory=list)
    interactive: dict[str, str] = field(default_factory=dict)
    scripts: list[str] = field(default_factory=list)
    _anchors: set[str] = field(default_factory=set, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.figure_format not in _MIME:
            raise ValueError(f"figure_format = {self.figure_format!r}: must be 'png' or 'svg'")

    def first_screen(self, items: Sequence[str]) -> None:
        """Set what a reader must see first: a boxed list under the title, before the contents
        (what the comparison shows, e.g. that the fins lack authority)."""
        self.lead = [str(i) for i in items]

    def heading(self, text: str, level: int = 2) -> None:
        """Add a heading (level 2 or deeper; the title is level 1). It is listed in the TOC."""
        if level < 2:
            raise ValueError(f"heading level = {level}: must be >= 2 (the title is level 1)")
        self.blocks.append(Heading(level, text, _anchor(text, self._anchors)))

    def paragraph(self, text: str) -> None:
        """Add a paragraph of plain text."""
        self.blocks.append(Paragraph(text))

    def bullets(self, items: list[str]) -> None:
        """Add a bulleted list."""
        self.blocks.append(Bullets(tuple(items)))

    def table(
        self,
        header: Sequence[str | tuple[str, str]],
        rows: Sequence[Sequence[Any]],
        formats: Sequence[str | None] | None = None,
    ) -> None:
        """Add a table.

        Parameters
        ----------
        header : sequence of str or (group, title)
            Column titles. A ``(group, title)`` pair sets the title under a group heading
            that spans the consecutive columns of the same group (a two-level header, e.g.
            plant over metric); Markdown shows it flattened, ``"group / title"``.
        rows : sequence of sequences
            Cells; numbers are formatted per column, NaN and None shown as a dash.
        formats : sequence of str or None, optional
            A number format per column (``".1f"``, ``".3e"``, ``"d"``); None, or a None entry,
            gives every number of the column the same decimals, chosen from its largest value
            (:func:`finroll.report.cells.auto_format`).
        """
        titles = [h[1] if isinstance(h, tuple) else h for h in header]
        groups = [h[0] if isinstance(h, tuple) else "" for h in header]
        specs = list(formats) if formats is not None else [None] * len(titles)
        if len(specs) != len(titles):
            raise ValueError(f"table formats: {len(specs)} given for {len(titles)} columns")
        for i, row in enumerate(rows):
            if len(row) != len(titles):
                raise ValueError(f"table row {i}: {len(row)} cells for {len(titles)} columns")
        columns = [[row[j] for row in rows] for j in range(len(titles))]
        cells = [format_column(col, spec) for col, spec in zip(columns, specs, strict=True)]
        numeric = [bool(col) and all(is_number(v) or v is None for v in col) for col in columns]
        table_rows = [list(r) for r in zip(*cells, strict=True)] if rows else []
        self.blocks.append(Table(titles, groups, table_rows, numeric))

    def figure(self, name: str, fig: Figure, caption: str) -> None:
        """Add a figure and close it; it is saved as ``name`` with the document's format's
        suffix (``roll.png`` becomes ``roll.svg`` for SVG) and embedded in the HTML."""
        import matplotlib.pyplot as plt

        name = PurePath(name).with_suffix(f".{self.figure_format}").name
        buf = io.BytesIO()
        # fixed ids and no date: the same figure gives the same bytes
        with plt.rc_context({"svg.hashsalt": "finroll"}):
            metadata = {"Date": None} if self.figure_format == "svg" else {}
            fig.savefig(buf, format=self.figure_format, dpi=_DPI, metadata=metadata)
        plt.close(fig)
        self.files[name] = buf.getvalue()
        self.blocks.append(FigureRef(name, caption, _MIME[self.figure_format]))

    def make_interactive(self, figure: str, html: str) -> None:
        """Show ``html`` (an interactive figure made by finroll, trusted markup) in place of
        the figure ``figure`` in the HTML page; the Markdown keeps the static figure."""
        name = PurePath(figure).with_suffix(f".{self.figure_format}").name
        self.interactive[name] = html

    def add_script(self, code: str) -> None:
        """Inline a script (finroll's own, or a library's shipped code) in the page's head:
        the page stays self-contained and loads nothing from another host."""
        self.scripts.append(code)

    def attach(self, name: str, data: bytes | str) -> None:
        """Add a data file written beside the report (CSV, JSON)."""
        self.files[name] = data.encode("utf-8") if isinstance(data, str) else data

    def headings(self) -> list[Heading]:
        """Every heading, in order (what the table of contents lists)."""
        return [b for b in self.blocks if isinstance(b, Heading)]

    # Rendering ----------------------------------------------------------------------------
    def to_markdown(self) -> str:
        """The document as Markdown (figures linked as files, a linked table of contents)."""
        out = [f"# {_md_text(self.title)}", ""]
        if self.lead:
            out += ["**What this shows**", ""] + [f"- {_md_text(i)}" for i in self.lead] + [""]
        heads = self.headings()
        if heads:
            top = min(h.level for h in heads)
            out += ["**Contents**", ""]
            out += [f"{'  ' * (h.level - top)}- [{_md_cell(h.text)}](#{h.anchor})" for h in heads]
            out.append("")
        for block in self.blocks:
            if isinstance(block, Heading):
                out += [f"{'#' * block.level} {_md_text(block.text)}", ""]
            elif isinstance(block, Table):
                out.append("| " + " | ".join(_md_cell(t) for t in block.flat_titles()) + " |")
                out.append("|" + "".join("---:|" if n else "---|" for n in block.numeric))
                out += ["| " + " | ".join(_md_cell(c) for c in r) + " |" for r in block.rows]
                out.append("")
            elif isinstance(block, Paragraph):
                out += [_md_text(block.text), ""]
            elif isinstance(block, Bullets):
                out += [f"- {_md_text(item)}" for item in block.items] + [""]
            elif isinstance(block, FigureRef):
                text = _md_text(block.caption)
                out += [f"![{text}]({block.name})", "", f"*{text}*", ""]
        return "\n".join(out)

    def to_html(self) -> str:
        """The document as one self-contained HTML page (figures embedded, text escaped;
        interactive figures and inlined scripts as given)."""
        from markupsafe import Markup

        images = {
            b.name: base64.b64encode(self.files[b.name]).decode("ascii")
            for b in self.blocks
            if isinstance(b, FigureRef)
        }
        # trusted: made by finroll's own code, never from user text
        interactive = {k: Markup(v) for k, v in self.interactive.items()}
        scripts = [Markup(_script_safe(code)) for code in self.scripts]
        return _template().render(
            doc=self,
            headings=self.headings(),
            images=images,
            interactive=interactive,
            scripts=scripts,
        )

    def write(
        self, out_dir: str | Path, stem: str = "report", keep: Collection[str] = ()
    ) -> list[Path]:
        """Make ``out_dir`` hold this report: ``stem.md``, ``stem.html`` and the attached files.

        The report is written whole into a staging folder and swapped in with one rename
        (:func:`finroll.folders.write_folder`): a reader finds the complete previous report
        or the
        complete new one, and files of an earlier report that this one has not are gone.

        Parameters
        ----------
        out_dir : path
            The report folder; new, empty, or holding an earlier finroll report.
        stem : str
            Name of the report files.
        keep : collection of str
            Other entries of ``out_dir`` that stay (e.g. campaign folders).

        Returns
        -------
        list of Path
            The written files, data and figures first, the reports last.
        """
        payload = dict(self.files)
        payload[f"{stem}.md"] = self.to_markdown().encode("utf-8")
        payload[f"{stem}.html"] = self.to_html().encode("utf-8")
        return write_folder(Path(out_dir), payload, keep=keep)


def _script_safe(code: str) -> str:
    """Script text that cannot end its ``<script>`` element early."""
    return code.replace("</script", "<\\/script").replace("<!--", "<\\!--")


@functools.cache
def _template() -> Any:
    """The report page template, autoescaping every value it is given."""
    import jinja2

    env = jinja2.Environment(
        loader=jinja2.PackageLoader("finroll.report", "templates"),
        autoescape=True,
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
    )
    return env.get_template("report.html.j2")
