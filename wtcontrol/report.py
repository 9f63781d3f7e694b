"""The reproduction report as Markdown with its figures, and as one self-contained HTML page.

Each study's ``report_section`` embeds a figure beside the table or claim it supports with
:func:`figure_md` (a relative image link and an italic caption line); :func:`write_report`
writes ``report.md`` and ``report.html`` -- the same text rendered by markdown-it-py
(CommonMark + tables), every image inlined as a base64 ``data:`` URI, each figure in a
``<figure>`` with its ``<figcaption>`` -- both atomically (:mod:`wtcontrol.runtime.files`).

A link to a picture that does not exist is an error naming the link, never a broken image.
"""

from __future__ import annotations

import base64
import html
import re
import textwrap
from pathlib import Path, PurePosixPath

from wtcontrol.core.errors import WtcontrolError
from wtcontrol.runtime.files import write_text_atomic

__all__ = ["figure_md", "image_links", "render_html", "write_report", "ReportError"]

#: image types the HTML page can inline, by suffix
_MIME = {".png": "image/png", ".svg": "image/svg+xml", ".jpg": "image/jpeg",
         ".jpeg": "image/jpeg"}
_IMG_LINK = re.compile(r"!\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")

CSS = """
body { font-family: system-ui, -apple-system, "Segoe UI", Roboto, sans-serif; line-height: 1.45;
       max-width: 70rem; margin: 2rem auto; padding: 0 1.2rem; color: #1d1d1f; }
h1, h2, h3 { line-height: 1.2; } h2 { border-bottom: 1px solid #ddd; padding-bottom: .2rem; }
table { border-collapse: collapse; margin: .8rem 0; font-size: .86rem; display: block;
        overflow-x: auto; }
th, td { border: 1px solid #d0d0d0; padding: .2rem .45rem; vertical-align: top; }
th { background: #f3f4f6; } tr:nth-child(even) td { background: #fafafa; }
code { background: #f3f4f6; padding: 0 .2rem; border-radius: 3px; font-size: .9em; }
figure { margin: 1rem 0 1.6rem; } figure img { max-width: 100%; height: auto;
        border: 1px solid #e5e5e5; }
figcaption { font-size: .9rem; color: #444; margin-top: .3rem; }
"""


class ReportError(WtcontrolError, ValueError):
    """The report links a figure that was not written."""


def figure_md(path: str | PurePosixPath, caption: str) -> str:
    """Markdown for one figure: the image and its caption below.

    Parameters
    ----------
    path : str or pathlib.PurePosixPath
        The image's link, relative to the report's folder.
    caption : str
        One sentence or two: what the figure shows and what to read from it.

    Returns
    -------
    str
        The image and the caption in italics.

    Raises
    ------
    ReportError
        If ``path`` is absolute or a URL.
    """
    p = str(PurePosixPath(path))
    if p.startswith("/") or "://" in p:
        raise ReportError(f"figure link {p!r}: must be relative to the report's folder")
    alt = re.split(r" — |: |; ", caption, maxsplit=1)[0].rstrip(".")
    alt = textwrap.shorten(alt.replace("[", "(").replace("]", ")"), 90, placeholder=" …")
    return f"![{alt}]({p})\n\n*{caption}*\n"


def image_links(markdown: str) -> list[str]:
    """Every image link of a Markdown text, in order.

    Parameters
    ----------
    markdown : str
        The text.

    Returns
    -------
    list of str
        The links.
    """
    return _IMG_LINK.findall(markdown)


def _data_uri(path: Path) -> str:
    mime = _MIME.get(path.suffix.lower())
    if mime is None:
        raise ReportError(f"{path}: cannot inline a {path.suffix!r} image (have {sorted(_MIME)})")
    return f"data:{mime};base64," + base64.b64encode(path.read_bytes()).decode("ascii")


def render_html(markdown: str, base: str | Path, title: str = "wtcontrol report") -> str:
    """A Markdown report as one self-contained HTML page, its images inlined.

    Parameters
    ----------
    markdown : str
        The report.
    base : str or pathlib.Path
        The folder the image links are relative to.
    title : str
        The page's title.

    Returns
    -------
    str
        The HTML page.

    Raises
    ------
    ReportError
        If an image link names a file that does not exist under ``base``.
    """
    from markdown_it import MarkdownIt

    base = Path(base)
    md = MarkdownIt("commonmark", {"html": False}).enable("table")
    tokens = md.parse(markdown)
    missing = []
    for tok in tokens:
        for child in tok.children or ():
            if child.type != "image":
                continue
            src = str(child.attrs.get("src", ""))
            f = base / src
            if not f.is_file():
                missing.append(src)
                continue
            child.attrs["src"] = _data_uri(f)
    if missing:
        raise ReportError(f"the report links {len(missing)} picture(s) not found under "
                          f"{base}: {missing}")
    body = md.renderer.render(tokens, md.options, {})
    # an image paragraph followed by its italic caption paragraph -> <figure>
    body = re.sub(r"<p>(<img [^>]*>)</p>\s*<p><em>(.*?)</em></p>",
                  r"<figure>\1<figcaption>\2</figcaption></figure>", body, flags=re.S)
    return ("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
            "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
            f"<title>{html.escape(title)}</title>\n<style>{CSS}</style>\n</head>\n<body>\n"
            f"{body}</body>\n</html>\n")


def write_report(out_dir: str | Path, markdown: str, stem: str = "report",
                 title: str = "wtcontrol reproduction report") -> tuple[Path, Path]:
    """Write ``<out_dir>/<stem>.md`` and the self-contained ``<out_dir>/<stem>.html``.

    Every image link must resolve inside ``out_dir``; it is checked before either file is
    written, and both are written atomically.

    Parameters
    ----------
    out_dir : str or pathlib.Path
        The report's folder.
    markdown : str
        The report.
    stem : str
        The files' name without extension.
    title : str
        The HTML page's title.

    Returns
    -------
    tuple of pathlib.Path
        The Markdown and HTML files.

    Raises
    ------
    ReportError
        If an image link does not resolve inside ``out_dir``.
    """
    out_dir = Path(out_dir)
    page = render_html(markdown, out_dir, title)
    md_path = write_text_atomic(out_dir / f"{stem}.md", markdown)
    html_path = write_text_atomic(out_dir / f"{stem}.html", page)
    return md_path, html_path
