"""The report: one document model rendered to Markdown and to a self-contained HTML page.

A report is a list of blocks (headings, paragraphs, Markdown tables, images, code). Markdown
refers to images by relative path; HTML embeds them as base64 data URIs so the page is one file.
"""

from __future__ import annotations

import base64
import html
import re
from dataclasses import dataclass, field


@dataclass(frozen=True)
class Block:
    """One element of the report. ``kind`` is heading, paragraph, table, image or code."""

    kind: str
    text: str = ""
    level: int = 2
    path: str = ""  # image: path relative to the report
    caption: str = ""
    data: bytes = field(default=b"", repr=False)  # image: PNG bytes for the HTML page


def heading(text: str, level: int = 2) -> Block:
    return Block("heading", text=text, level=level)


def paragraph(text: str) -> Block:
    return Block("paragraph", text=text)


def table(markdown: str, caption: str = "") -> Block:
    """A Markdown pipe table (as written by the table stages)."""
    return Block("table", text=markdown, caption=caption)


def image(path: str, data: bytes, caption: str = "") -> Block:
    return Block("image", path=path, data=data, caption=caption)


def code(text: str) -> Block:
    return Block("code", text=text)


_BOLD = re.compile(r"\*\*(.+?)\*\*")
_ITALIC = re.compile(r"(?<![\w*])\*(?!\s)([^*]+?)\*(?![\w*])")
_CODE = re.compile(r"`([^`]+)`")
_LINK = re.compile(r"\[([^\]]+)\]\(([^)\s]+)\)")


def inline_markdown_to_html(text: str) -> str:
    """Escape HTML, then turn ``**bold**``, ``*italic*``, ```code``` and ``[text](url)`` into tags."""
    out = html.escape(text, quote=False)
    out = _CODE.sub(r"<code>\1</code>", out)
    out = _BOLD.sub(r"<b>\1</b>", out)
    out = _ITALIC.sub(r"<i>\1</i>", out)
    return _LINK.sub(r'<a href="\2">\1</a>', out)


def _split_row(line: str) -> list[str]:
    line = line.strip()
    if line.startswith("|"):
        line = line[1:]
    if line.endswith("|") and not line.endswith("\\|"):
        line = line[:-1]
    cells = re.split(r"(?<!\\)\|", line)
    return [c.strip().replace("\\|", "|") for c in cells]


def _alignment(cell: str) -> str:
    cell = cell.strip()
    if cell.startswith(":") and cell.endswith(":"):
        return "center"
    if cell.endswith(":"):
        return "right"
    return "left"


def markdown_table_to_html(markdown: str) -> str:
    """A GitHub-style pipe table as an HTML ``<table>``; bold and code spans kept.

    Raises
    ------
    ValueError
        When the text has no header and separator line.
    """
    lines = [ln for ln in markdown.strip().splitlines() if ln.strip()]
    if len(lines) < 2 or not re.fullmatch(r"\s*\|?\s*:?-+:?\s*(\|\s*:?-+:?\s*)*\|?\s*", lines[1]):
        raise ValueError("not a Markdown pipe table (header and --- separator expected)")
    header = _split_row(lines[0])
    aligns = [_alignment(c) for c in _split_row(lines[1])]
    aligns += ["left"] * (len(header) - len(aligns))

    def row(cells: list[str], tag: str) -> str:
        cells = cells + [""] * (len(header) - len(cells))
        return "<tr>" + "".join(
            f'<{tag} style="text-align:{a}">{inline_markdown_to_html(c)}</{tag}>' for c, a in zip(cells, aligns)
        ) + "</tr>"

    body = "\n".join(row(_split_row(ln), "td") for ln in lines[2:])
    return f"<table>\n<thead>{row(header, 'th')}</thead>\n<tbody>\n{body}\n</tbody>\n</table>"


def render_markdown(title: str, blocks: list[Block]) -> str:
    """The report as Markdown; images by their relative ``path``."""
    parts = [f"# {title}", ""]
    for b in blocks:
        if b.kind == "heading":
            parts += ["#" * max(2, min(b.level, 6)) + " " + b.text, ""]
        elif b.kind == "paragraph":
            parts += [b.text, ""]
        elif b.kind == "table":
            if b.caption:
                parts += [f"*{b.caption}*", ""]
            parts += [b.text.strip(), ""]
        elif b.kind == "image":
            parts += [f"![{b.caption}]({b.path})", ""]
            if b.caption:
                parts += [f"*{b.caption}*", ""]
        elif b.kind == "code":
            parts += ["```", b.text.rstrip("\n"), "```", ""]
        else:
            raise ValueError(f"unknown block kind {b.kind!r}")
    return "\n".join(parts).rstrip("\n") + "\n"


_CSS = """
body{font-family:-apple-system,Segoe UI,Helvetica,Arial,sans-serif;max-width:1200px;margin:2em auto;padding:0 1em;color:#222;line-height:1.45}
h1{border-bottom:2px solid #444;padding-bottom:.2em} h2{border-bottom:1px solid #bbb;margin-top:2em}
table{border-collapse:collapse;margin:.6em 0 1.2em;font-size:.86em}
th,td{border:1px solid #ccc;padding:.25em .55em;vertical-align:top} thead th{background:#eef1f5}
tbody tr:nth-child(even){background:#f7f7f7}
figure{margin:1em 0} figure img{max-width:100%;border:1px solid #ddd} figcaption{font-size:.85em;color:#555}
pre{background:#f5f5f5;padding:.6em;overflow-x:auto;font-size:.8em} code{font-size:.9em} td code{word-break:break-all;font-size:.8em}
.caption{font-size:.85em;color:#555;font-style:italic}
""".strip()


def render_html(title: str, blocks: list[Block]) -> str:
    """The report as one self-contained HTML page (images embedded as base64 PNG)."""
    body = [f"<h1>{html.escape(title)}</h1>"]
    for b in blocks:
        if b.kind == "heading":
            level = max(2, min(b.level, 6))
            anchor = re.sub(r"[^a-z0-9]+", "-", b.text.lower()).strip("-")
            body.append(f'<h{level} id="{anchor}">{inline_markdown_to_html(b.text)}</h{level}>')
        elif b.kind == "paragraph":
            body.append(f"<p>{inline_markdown_to_html(b.text)}</p>")
        elif b.kind == "table":
            if b.caption:
                body.append(f'<p class="caption">{inline_markdown_to_html(b.caption)}</p>')
            try:
                body.append(markdown_table_to_html(b.text))
            except ValueError:
                body.append(f"<pre>{html.escape(b.text)}</pre>")
        elif b.kind == "image":
            encoded = base64.b64encode(b.data).decode("ascii")
            caption = f"<figcaption>{inline_markdown_to_html(b.caption)}</figcaption>" if b.caption else ""
            body.append(f'<figure><img alt="{html.escape(b.caption)}" src="data:image/png;base64,{encoded}">{caption}</figure>')
        elif b.kind == "code":
            body.append(f"<pre>{html.escape(b.text)}</pre>")
        else:
            raise ValueError(f"unknown block kind {b.kind!r}")
    return (
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
        f"<title>{html.escape(title)}</title>\n<style>\n{_CSS}\n</style>\n</head>\n<body>\n"
        + "\n".join(body)
        + "\n</body>\n</html>\n"
    )
