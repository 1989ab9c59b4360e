"""The report document model: Markdown and self-contained HTML rendering."""

import base64

import pytest

from affordlearn.analysis import report as doc

PNG = b"\x89PNG\r\n\x1a\n" + b"\x00" * 16


def test_markdown_table_to_html_keeps_bold_alignment_and_escapes():
    md = "| name | F1 |\n|:--|--:|\n| **a<b** | 0.5 \\| 0.6 |\n| c | `x` |\n"
    out = doc.markdown_table_to_html(md)
    assert out.count("<tr>") == 3
    assert '<th style="text-align:right">F1</th>' in out
    assert "<b>a&lt;b</b>" in out
    assert "0.5 | 0.6" in out  # an escaped pipe stays inside its cell
    assert "<code>x</code>" in out


def test_markdown_table_to_html_rejects_non_tables():
    with pytest.raises(ValueError, match="pipe table"):
        doc.markdown_table_to_html("just text\nmore text")


def test_render_markdown_and_html():
    blocks = [
        doc.heading("Results"),
        doc.paragraph("see **this**"),
        doc.table("| a |\n|---|\n| 1 |", "a table"),
        doc.image("figures/x.png", PNG, "a figure"),
        doc.code("stage key"),
    ]
    md = doc.render_markdown("Title", blocks)
    assert md.startswith("# Title\n") and "## Results" in md and "![a figure](figures/x.png)" in md
    assert "```\nstage key\n```" in md
    page = doc.render_html("Title <1>", blocks)
    assert "<title>Title &lt;1&gt;</title>" in page
    assert '<h2 id="results">Results</h2>' in page
    encoded = page.split('src="data:image/png;base64,')[1].split('"')[0]
    assert base64.b64decode(encoded) == PNG
    assert "<td" in page and "<b>this</b>" in page


def test_html_falls_back_to_preformatted_text_for_a_broken_table():
    page = doc.render_html("t", [doc.table("not | a table")])
    assert "<pre>not | a table</pre>" in page


def test_unknown_block_kind():
    with pytest.raises(ValueError):
        doc.render_markdown("t", [doc.Block("video")])


def test_inline_markdown():
    assert doc.inline_markdown_to_html("*Title*: 2 * 3 = 6") == "<i>Title</i>: 2 * 3 = 6"
    assert doc.inline_markdown_to_html("**bold** <tag>") == "<b>bold</b> &lt;tag&gt;"
    assert doc.inline_markdown_to_html("[paper](https://x.org/a)") == '<a href="https://x.org/a">paper</a>'
