"""A tiny document model rendered both to Markdown and to one self-contained HTML file.

One structure, two renderers, so the two versions of the report can never disagree. The Markdown
links figures and tables by relative path (it lives beside them); the HTML embeds them as data
URIs, so it can be mailed or uploaded alone.
"""

from __future__ import annotations

import base64
import html
import math
import mimetypes
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

DASH = "\u2014"  # shown for a value with no meaning (its footnote says why)
EMBED_LIMIT = 2_000_000  # bytes: larger linked files are linked by path in the HTML too


@dataclass(frozen=True)
class Cell:
    """A table value with emphasis (``bold``), a footnote mark and a CSS class (HTML only)."""

    value: object
    bold: bool = False
    mark: str = ""
    css: str = ""


@dataclass(frozen=True)
class Link:
    """Inline link; a local ``Path`` target is embedded as a download in the HTML."""

    text: str
    target: str | Path


@dataclass
class Block:
    kind: str  # heading | text | table | image | code | list
    content: object
    extra: dict = field(default_factory=dict)


@dataclass
class Document:
    title: str
    blocks: list[Block] = field(default_factory=list)

    def heading(self, text: str, level: int = 2) -> str:
        """Add a heading; returns its anchor (the same in both renderings)."""
        self.blocks.append(Block("heading", text, {"level": level}))
        return slug(text)

    def text(self, *parts: str | Link) -> None:
        self.blocks.append(Block("text", list(parts)))

    def bullets(self, items: list[list[str | Link] | str]) -> None:
        self.blocks.append(Block("list", [i if isinstance(i, list) else [i] for i in items]))

    def code(self, text: str) -> None:
        self.blocks.append(Block("code", text))

    def table(self, frame, caption: str | None = None, digits: int = 4,
              notes: list[tuple[str, str]] | None = None) -> None:
        """``frame`` may hold ``Cell`` values; ``notes`` are (mark, text) footnotes under it."""
        self.blocks.append(Block("table", frame, {"caption": caption, "digits": digits,
                                                  "notes": list(notes or [])}))

    def image(self, path: Path, caption: str) -> None:
        self.blocks.append(Block("image", Path(path), {"caption": caption}))

    # -- rendering ---------------------------------------------------------------------------
    def to_markdown(self, base: Path) -> str:
        out = [f"# {self.title}", ""]
        for b in self.blocks:
            if b.kind == "heading":
                out += ["#" * b.extra["level"] + " " + str(b.content), ""]
            elif b.kind == "text":
                out += [_md_inline(b.content, base), ""]
            elif b.kind == "list":
                out += [f"- {_md_inline(item, base)}" for item in b.content] + [""]
            elif b.kind == "code":
                out += ["```", str(b.content).rstrip(), "```", ""]
            elif b.kind == "table":
                if b.extra["caption"]:
                    out += [f"*{b.extra['caption']}*", ""]
                out += markdown_table(b.content, b.extra["digits"]) + [""]
                out += [(f"<sup>{m}</sup> " if m else "") + f"{n}  " for m, n in b.extra["notes"]]
                if b.extra["notes"]:
                    out += [""]
            elif b.kind == "image":
                out += [f"![{b.extra['caption']}]({_rel(b.content, base)})", "",
                        f"*{b.extra['caption']}*", ""]
        return "\n".join(out)

    def to_html(self, base: Path) -> str:
        body = [f"<h1>{html.escape(self.title)}</h1>"]
        for b in self.blocks:
            if b.kind == "heading":
                lvl = b.extra["level"]
                body.append(f"<h{lvl} id='{slug(str(b.content))}'>{html.escape(str(b.content))}"
                            f"</h{lvl}>")
            elif b.kind == "text":
                body.append(f"<p>{_html_inline(b.content, base)}</p>")
            elif b.kind == "list":
                body.append("<ul>" + "".join(f"<li>{_html_inline(i, base)}</li>" for i in b.content)
                            + "</ul>")
            elif b.kind == "code":
                body.append(f"<pre>{html.escape(str(b.content))}</pre>")
            elif b.kind == "table":
                body.append(_html_table(b.content, b.extra["digits"], b.extra["caption"],
                                        b.extra["notes"]))
            elif b.kind == "image":
                cap = html.escape(b.extra["caption"])
                body.append(f"<figure><img src='{_data_uri(b.content, base)}' alt='{cap}'>"
                            f"<figcaption>{cap}</figcaption></figure>")
        return (f"<!doctype html><html><head><meta charset='utf-8'><title>{html.escape(self.title)}"
                f"</title><style>{STYLE}</style></head><body>\n" + "\n".join(body)
                + "\n</body></html>\n")


STYLE = (
    "body{font-family:system-ui,sans-serif;max-width:1150px;margin:2em auto;padding:0 1em;"
    "line-height:1.4;color:#222}"
    "h2{border-bottom:1px solid #ccc;padding-bottom:.2em;margin-top:2em}"
    "table{border-collapse:collapse;margin:.4em 0 .3em;font-size:.86em}"
    "p.cap{font-style:italic;margin:1.2em 0 .2em;font-size:.92em}td.dash{text-align:center}"
    "td,th{border:1px solid #bbb;padding:3px 7px;vertical-align:top}"
    "td{text-align:right;white-space:nowrap}td.txt{text-align:left;white-space:normal}"
    "th{background:#eee;text-align:left}"
    "sup{line-height:0}td.holds{background:#d9f2d9;font-weight:600}"
    "td.fails{background:#f8d7d3;font-weight:600}"
    "td.na{background:#eee;color:#555;font-weight:600}"
    ".notes{font-size:.8em;color:#444;margin:0 0 1.4em}"
    "figure{margin:1em 0 1.8em}img{max-width:100%}figcaption{font-size:.9em;color:#333}"
    "pre{background:#f4f4f4;padding:.5em;overflow-x:auto}code{background:#f4f4f4;padding:0 2px}"
    "@media print{body{max-width:none;margin:0;font-size:10pt}figure,tr{break-inside:avoid}}"
)


def slug(text: str) -> str:
    """GitHub's heading anchor: lower case, punctuation dropped, spaces to hyphens."""
    return re.sub(r"[^\w\- ]", "", text.strip().lower()).replace(" ", "-")


def format_value(value, digits: int = 4) -> str:
    """Numbers to ``digits`` significant figures; very small or large ones in exponent form."""
    if isinstance(value, Cell):
        return format_value(value.value, digits)
    if value is None:
        return ""
    if isinstance(value, float):
        if not math.isfinite(value):
            return "" if math.isnan(value) else str(value)
        if value != 0 and (abs(value) < 1e-3 or abs(value) >= 1e6):
            return f"{value:.{max(digits - 1, 1)}e}"
        return f"{value:.{digits}g}"
    return str(value)


def _cell(value) -> Cell:
    return value if isinstance(value, Cell) else Cell(value)


def markdown_table(frame, digits: int) -> list[str]:
    """The lines of ``frame`` as a Markdown table, numbers to ``digits`` significant digits."""
    cols = [str(c) for c in frame.columns]

    def md(v) -> str:
        c = _cell(v)
        text = format_value(c.value, digits).replace("|", "\\|").replace("\n", " ")
        if c.bold and text:
            text = f"**{text}**"
        return text + (f"<sup>{c.mark}</sup>" if c.mark else "")

    rows = [[md(v) for v in row] for row in frame.itertuples(index=False, name=None)]
    lines = ["| " + " | ".join(cols) + " |", "|" + "|".join(" --- " for _ in cols) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return lines


def _html_table(frame, digits: int, caption: str | None, notes: list[str]) -> str:
    head = "".join(f"<th>{html.escape(str(c))}</th>" for c in frame.columns)

    def td(v) -> str:
        c = _cell(v)
        text = _html_marks(format_value(c.value, digits))
        if c.bold and text:
            text = f"<strong>{text}</strong>"
        if c.mark:
            text += f"<sup>{html.escape(c.mark)}</sup>"
        numeric = isinstance(c.value, int | float) and not isinstance(c.value, bool)
        kind = "dash" if c.value == DASH else "" if numeric else "txt"
        css = " ".join(x for x in (c.css, kind) if x)
        return f"<td class='{css}'>{text}</td>" if css else f"<td>{text}</td>"

    rows = "".join("<tr>" + "".join(td(v) for v in row) + "</tr>"
                   for row in frame.itertuples(index=False, name=None))
    cap = f"<p class='cap'>{_html_marks(caption)}</p>" if caption else ""
    foot = ("<div class='notes'>" + "<br>".join((f"<sup>{html.escape(m)}</sup> " if m else "")
                                                 + _html_marks(n) for m, n in notes) + "</div>"
            if notes else "")
    return f"{cap}<table><thead><tr>{head}</tr></thead><tbody>{rows}</tbody></table>{foot}"


_INLINE = re.compile(r"`([^`]*)`|\*\*([^*]+)\*\*")


def _md_inline(parts, base: Path) -> str:
    return "".join(f"[{p.text}]({_href(p.target, base)})" if isinstance(p, Link) else str(p)
                   for p in parts)


def _html_inline(parts, base: Path) -> str:
    out = []
    for p in parts:
        if isinstance(p, Link):
            target = p.target
            if isinstance(target, Path) and target.is_file() and target.stat().st_size <= EMBED_LIMIT:
                out.append(f"<a href='{_data_uri(target, base)}' download='{html.escape(target.name)}'>"
                           f"{_html_marks(p.text)}</a>")
            else:
                out.append(f"<a href='{html.escape(_href(target, base))}'>{_html_marks(p.text)}</a>")
        else:
            out.append(_html_marks(str(p)))
    return "".join(out)


def _html_marks(text: str) -> str:
    """Escape, then render `code` and **bold** spans (the only inline markup the report uses)."""
    out, pos = [], 0
    for m in _INLINE.finditer(text):
        out.append(html.escape(text[pos:m.start()]))
        if m.group(1) is not None:
            out.append(f"<code>{html.escape(m.group(1))}</code>")
        else:
            out.append(f"<strong>{html.escape(m.group(2))}</strong>")
        pos = m.end()
    out.append(html.escape(text[pos:]))
    return "".join(out)


def _href(target, base: Path) -> str:
    return _rel(target, base) if isinstance(target, Path) else str(target)


def _data_uri(path: Path, base: Path) -> str:
    """``path`` as a data URI (the figure travels inside the HTML); a missing file by path."""
    path = Path(path)
    if not path.is_file():
        return html.escape(_rel(path, base))
    mime = mimetypes.guess_type(path.name)[0] or "application/octet-stream"
    return f"data:{mime};base64,{base64.b64encode(path.read_bytes()).decode('ascii')}"


def _rel(path: Path, base: Path) -> str:
    return os.path.relpath(Path(path).resolve(), Path(base).resolve())
