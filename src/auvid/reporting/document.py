"""A tiny document model rendered both to Markdown and to standalone HTML.

One structure, two renderers, so the two versions of the report can never disagree.
"""

from __future__ import annotations

import html
import math
from dataclasses import dataclass, field
from pathlib import Path


@dataclass
class Block:
    kind: str  # heading | text | table | image | code
    content: object
    extra: dict = field(default_factory=dict)


@dataclass
class Document:
    title: str
    blocks: list[Block] = field(default_factory=list)

    def heading(self, text: str, level: int = 2) -> None:
        self.blocks.append(Block("heading", text, {"level": level}))

    def text(self, text: str) -> None:
        self.blocks.append(Block("text", text))

    def code(self, text: str) -> None:
        self.blocks.append(Block("code", text))

    def table(self, frame, caption: str | None = None, digits: int = 4) -> None:
        self.blocks.append(Block("table", frame, {"caption": caption, "digits": digits}))

    def image(self, path: Path, caption: str) -> None:
        self.blocks.append(Block("image", Path(path), {"caption": caption}))

    # -- rendering ---------------------------------------------------------------------------
    def to_markdown(self, base: Path) -> str:
        out = [f"# {self.title}", ""]
        for b in self.blocks:
            if b.kind == "heading":
                out += ["#" * b.extra["level"] + " " + str(b.content), ""]
            elif b.kind == "text":
                out += [str(b.content), ""]
            elif b.kind == "code":
                out += ["```", str(b.content).rstrip(), "```", ""]
            elif b.kind == "table":
                if b.extra["caption"]:
                    out += [f"*{b.extra['caption']}*", ""]
                out += _markdown_table(b.content, b.extra["digits"]) + [""]
            elif b.kind == "image":
                out += [f"![{b.extra['caption']}]({_rel(b.content, base)})", ""]
        return "\n".join(out)

    def to_html(self, base: Path) -> str:
        body = [f"<h1>{html.escape(self.title)}</h1>"]
        for b in self.blocks:
            if b.kind == "heading":
                lvl = b.extra["level"]
                body.append(f"<h{lvl}>{html.escape(str(b.content))}</h{lvl}>")
            elif b.kind == "text":
                body.append(f"<p>{_inline_html(str(b.content))}</p>")
            elif b.kind == "code":
                body.append(f"<pre>{html.escape(str(b.content))}</pre>")
            elif b.kind == "table":
                body.append(_html_table(b.content, b.extra["digits"], b.extra["caption"]))
            elif b.kind == "image":
                body.append(f'<figure><img src="{html.escape(_rel(b.content, base))}" '
                            f'alt="{html.escape(b.extra["caption"])}"><figcaption>'
                            f'{html.escape(b.extra["caption"])}</figcaption></figure>')
        style = ("body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em}"
                 "table{border-collapse:collapse;margin:.5em 0 1.5em;font-size:.85em}"
                 "td,th{border:1px solid #bbb;padding:2px 6px;text-align:right}"
                 "th{background:#eee}img{max-width:100%}pre{background:#f4f4f4;padding:.5em}")
        return (f"<!doctype html><html><head><meta charset='utf-8'><title>{html.escape(self.title)}"
                f"</title><style>{style}</style></head><body>\n" + "\n".join(body)
                + "\n</body></html>\n")


def format_value(value, digits: int = 4) -> str:
    """Numbers to ``digits`` significant figures; very small or large ones in exponent form."""
    if value is None:
        return ""
    if isinstance(value, float):
        if not math.isfinite(value):
            return "" if math.isnan(value) else str(value)
        if value != 0 and (abs(value) < 1e-3 or abs(value) >= 1e6):
            return f"{value:.{max(digits - 1, 1)}e}"
        return f"{value:.{digits}g}"
    return str(value)


def _markdown_table(frame, digits: int) -> list[str]:
    cols = [str(c) for c in frame.columns]
    rows = [[format_value(v, digits).replace("|", "\\|") for v in row]
            for row in frame.itertuples(index=False, name=None)]
    lines = ["| " + " | ".join(cols) + " |", "|" + "|".join(" --- " for _ in cols) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return lines


def _html_table(frame, digits: int, caption: str | None) -> str:
    head = "".join(f"<th>{html.escape(str(c))}</th>" for c in frame.columns)
    rows = "".join(
        "<tr>" + "".join(f"<td>{html.escape(format_value(v, digits))}</td>" for v in row) + "</tr>"
        for row in frame.itertuples(index=False, name=None)
    )
    cap = f"<caption>{html.escape(caption)}</caption>" if caption else ""
    return f"<table>{cap}<thead><tr>{head}</tr></thead><tbody>{rows}</tbody></table>"


def _inline_html(text: str) -> str:
    """Escape, then render `code` spans (the only inline markup the report uses)."""
    parts = html.escape(text).split("`")
    return "".join(f"<code>{p}</code>" if i % 2 else p for i, p in enumerate(parts))


def _rel(path: Path, base: Path) -> str:
    import os

    return os.path.relpath(Path(path).resolve(), Path(base).resolve())
