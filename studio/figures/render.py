"""Figures as bytes: HTML (plotly.js beside it), SVG and PNG (kaleido driving a system
Chrome/Chromium), plus the ``index.html`` listing. Nothing here writes files.

Static images use kaleido ≥ 1 (plotly's documented image exporter), which drives an
installed Chrome or Chromium: found on ``PATH`` (Debian's ``chromium``, which
``scripts/test`` installs) or named by the ``BROWSER_PATH`` environment variable. It needs
no network: plotly.js comes from the plotly package.
"""

from __future__ import annotations

import asyncio
import contextlib
import html
import logging
from collections.abc import Callable, Iterator
from typing import Any

from studio.design import Design, short_hash
from studio.figures.base import HEIGHT_PX, WIDTH_PX, FigureInfo

FORMATS: tuple[str, ...] = ("html", "svg", "png")
"""Output formats of ``studio figures --format``."""

RENDER_TIMEOUT_S = 120.0
"""Longest wait for one image from the browser (s)."""

BROWSER_LOGGERS: tuple[str, ...] = ("choreographer", "kaleido", "logistro")
"""Loggers of kaleido's browser driver, kept off the user's stderr while images render: a
garbled message on Chromium's pipe was logged there as a traceback (and dropped); a render
that really fails raises :class:`FigureError` with one sentence instead."""

PLOTLY_JS = "plotly.min.js"
"""File name of the plotly.js bundle the HTML figures load (written once per folder)."""


class FigureError(RuntimeError):
    """A figure could not be rendered (e.g. no Chrome/Chromium for static images)."""


def plotly_js() -> str:
    """The plotly.js bundle shipped with the plotly package (for offline HTML)."""
    from plotly.offline import get_plotlyjs

    return get_plotlyjs()


def figure_html(fig: Any, info: FigureInfo) -> str:
    """A standalone HTML page for one figure, loading ``plotly.min.js`` from its folder."""
    body = fig.to_html(full_html=False, include_plotlyjs="directory",
                       default_width=f"{WIDTH_PX}px", default_height=f"{HEIGHT_PX}px")
    return ("<!DOCTYPE html>\n<html><head><meta charset='utf-8'>"
            f"<title>{html.escape(info.caption_line())}</title>"
            "<style>body{font-family:sans-serif;margin:1.5em;max-width:960px}</style></head>"
            f"<body>{body}{_caption_block(info)}</body></html>\n")


def figure_images(figs: list[tuple[str, Any]], fmt: str, *,
                  progress: Callable[[str], None] | None = None) -> dict[str, bytes]:
    """SVG or PNG bytes of each (name, figure), rendered by one kaleido browser.

    MathJax is off (the figures use Unicode, and kaleido's default would fetch it from a
    CDN) and plotly.js is the plotly package's own, so nothing touches the network.
    ``progress(name)`` is called after each image. Raises :class:`FigureError` when no
    browser can be started or rendering fails.
    """
    if fmt not in ("svg", "png"):
        raise ValueError(f"format = {fmt!r}: static formats are svg, png")
    import kaleido

    opts = {"format": fmt, "width": WIDTH_PX, "height": HEIGHT_PX,
            "scale": 1 if fmt == "svg" else 1.5}

    async def render() -> dict[str, bytes]:
        out: dict[str, bytes] = {}
        async with kaleido.Kaleido(n=1, timeout=RENDER_TIMEOUT_S, mathjax=False) as k:
            for name, fig in figs:
                out[name] = bytes(await k.calc_fig(fig.to_dict(), opts=opts))
                if progress is not None:
                    progress(name)
        return out

    try:
        with quiet_browser_logs():
            return asyncio.run(render())
    except Exception as exc:
        raise FigureError(_no_browser(exc)) from None


@contextlib.contextmanager
def quiet_browser_logs() -> Iterator[None]:
    """Silence the :data:`BROWSER_LOGGERS` (and every logger below them) for the block."""
    manager = logging.Logger.manager
    loggers = [logging.getLogger(name) for name in BROWSER_LOGGERS]
    loggers += [lg for name, lg in list(manager.loggerDict.items())
                if isinstance(lg, logging.Logger) and name.split(".")[0] in BROWSER_LOGGERS]
    saved = [(lg, lg.level, lg.disabled) for lg in loggers]
    for lg in loggers:
        lg.disabled = True  # existing loggers drop every record;
        if lg.name in BROWSER_LOGGERS:
            lg.setLevel(logging.CRITICAL + 1)  # ones created meanwhile inherit this level
    try:
        yield
    finally:
        for lg, level, disabled in saved:
            lg.setLevel(level)
            lg.disabled = disabled


def _no_browser(exc: BaseException) -> str:
    why = str(exc).split(". ")[0][:200]
    return (f"static images need Chrome or Chromium for plotly's kaleido ({type(exc).__name__}: "
            f"{why}); install it (Debian/Ubuntu: apt-get install chromium) or set BROWSER_PATH "
            "to its executable, or use --format html")


def _caption_block(info: FigureInfo) -> str:
    parts = [f"<p class='cap'><b>{html.escape(info.caption_line())}.</b> "
             f"{html.escape(info.caption)}</p>"]
    if info.seed_caption:
        parts.append(f"<p class='seed'>Seed caption: <i>{html.escape(info.seed_caption)}</i></p>")
    if info.note:
        parts.append(f"<p class='note'>Note: {html.escape(info.note)}</p>")
    return "".join(parts)


def index_html(design: Design, items: list[tuple[FigureInfo, str]], fmt: str,
               skipped: list[tuple[FigureInfo, str]]) -> str:
    """The ``index.html`` listing every figure (``items``: info and file name) with its
    caption, equations and note; ``skipped`` lists figures that could not be drawn and why."""
    rows = []
    for info, name in items:
        ref = html.escape(name)
        if fmt == "html":
            view = f"<p><a href='{ref}'>open {ref}</a></p>"
        else:
            view = f"<a href='{ref}'><img src='{ref}' alt='{html.escape(info.title)}'></a>"
        rows.append(f"<section id='{html.escape(info.key)}'><h2>{html.escape(info.caption_line())}"
                    f"</h2>{view}{_caption_block(info)}</section>")
    for info, why in skipped:
        rows.append(f"<section><h2>{html.escape(info.caption_line())}</h2>"
                    f"<p class='note'>Not drawn: {html.escape(why)}</p></section>")
    toc = "".join(f"<li><a href='#{html.escape(i.key)}'>{html.escape(i.caption_line())}</a></li>"
                  for i, _ in items)
    title = f"Figures of the seed reproduced by the studio — {design.name}"
    return (
        "<!DOCTYPE html>\n<html><head><meta charset='utf-8'>"
        f"<title>{html.escape(title)}</title><style>"
        "body{font-family:sans-serif;margin:1.5em;max-width:1000px}img{max-width:100%;"
        "border:1px solid #ddd}.note{color:#8a4b00}.seed{color:#444}section{margin-bottom:2em}"
        "</style></head><body>"
        f"<h1>{html.escape(title)}</h1>"
        f"<p>Design <b>{html.escape(design.name)}</b> (hash {short_hash(design)}); the Chapter 4 "
        "constraint spaces depend on the rotor count only and are drawn for n = 4–12. Equation "
        "and figure numbers refer to the seed dissertation; notes name the README's errata.</p>"
        f"<ol>{toc}</ol>" + "".join(rows) + "</body></html>\n")
