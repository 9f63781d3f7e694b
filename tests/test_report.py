"""The report writer (wtcontrol.report): figures with captions, one self-contained HTML page."""

import base64

import pytest

from wtcontrol.report import ReportError, figure_md, image_links, write_report

# a 1x1 PNG (red pixel)
PNG = base64.b64decode(
    "iVBORw0KGgoAAAANSUhEUgAAAAEAAAABCAYAAAAfFcSJAAAADUlEQVR42mP8z8DwHwAFBQIAX8jx0gAAAABJRU5ErkJggg==")


def test_figure_md_links_relatively_with_a_caption():
    md = figure_md("sec6_3/fig.png", "Fig. 6.3 — frequency. Dotted: the band.")
    assert md.startswith("![Fig. 6.3](sec6_3/fig.png)\n\n*Fig. 6.3 — frequency. Dotted")
    assert image_links(md) == ["sec6_3/fig.png"]
    with pytest.raises(ReportError, match="relative"):
        figure_md("/abs/fig.png", "x")


def test_html_inlines_images_in_figures(tmp_path):
    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "f.png").write_bytes(PNG)
    text = "# T\n\n| x | y |\n|---|---|\n| 1 | 2 |\n\n" + figure_md("a/f.png", "Caption one.")
    md_path, html_path = write_report(tmp_path, text)
    assert md_path.read_text() == text
    page = html_path.read_text()
    assert "<table>" in page and page.count("<img ") == 1
    assert 'src="data:image/png;base64,' + base64.b64encode(PNG).decode() in page
    assert "<figure><img " in page and "<figcaption>Caption one.</figcaption></figure>" in page
    assert "a/f.png" not in page  # nothing left to fetch
    assert not list(tmp_path.glob(".*.tmp"))


def test_missing_picture_is_an_error_naming_it(tmp_path):
    text = figure_md("a/missing.png", "Gone.")
    with pytest.raises(ReportError, match=r"a/missing\.png"):
        write_report(tmp_path, text)
    assert not (tmp_path / "report.md").exists()  # checked before anything is written
