"""Sphinx extension: math rendered at build time, so the site needs no MathJax (a CDN).

``$...$`` and ``$$...$$`` (MyST's dollarmath) and the ``{math}`` role/directive become
SVG images drawn by matplotlib's mathtext (a TeX subset: fractions, roots, accents such
as ``\\dot{x}``, Greek, sub/superscripts; no environments such as ``aligned``: write one
equation per block), embedded as ``data:`` URIs. A formula mathtext cannot parse is a
Sphinx warning, so ``-W`` fails the build on it.
"""

from __future__ import annotations

import base64
import functools
import io
from typing import Any

from docutils import nodes
from sphinx.util import logging

logger = logging.getLogger(__name__)

INLINE_SIZE = 11.0  # pt, about the theme's body text
BLOCK_SIZE = 13.0


@functools.cache
def render(latex: str, size: float) -> tuple[str, float]:
    """(SVG as a data URI, depth below the baseline in pt) of one formula."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import mathtext, rcParams
    from matplotlib.font_manager import FontProperties

    rcParams["mathtext.fontset"] = "cm"
    rcParams["svg.hashsalt"] = "diffdrive-docs"
    buffer = io.BytesIO()
    depth = mathtext.math_to_image(f"${latex}$", buffer, prop=FontProperties(size=size),
                                   format="svg")
    data = base64.b64encode(buffer.getvalue()).decode("ascii")
    return f"data:image/svg+xml;base64,{data}", float(depth or 0.0)


def _image(self: Any, node: nodes.Element, size: float, css: str) -> str | None:
    latex = node.astext() if "latex" not in node else node["latex"]
    latex = " ".join(latex.split())
    try:
        uri, depth = render(latex, size)
    except Exception as error:  # mathtext raises ValueError with the parse position
        logger.warning("mathtext cannot draw %r: %s", latex,
                       str(error).splitlines()[0] if str(error) else error, location=node)
        return None
    alt = self.encode(latex)
    return (f'<img class="{css}" src="{uri}" alt="{alt}" '
            f'style="vertical-align: -{depth:.2f}pt"/>')


def visit_math(self: Any, node: nodes.Element) -> None:
    html = _image(self, node, INLINE_SIZE, "math-inline")
    self.body.append(html if html else f"<code>{self.encode(node.astext())}</code>")
    raise nodes.SkipNode


def visit_displaymath(self: Any, node: nodes.Element) -> None:
    html = _image(self, node, BLOCK_SIZE, "math-block")
    number = ""
    if node.get("number"):
        number = f'<span class="eqno">({node["number"]})</span>'
    self.body.append(f'<div class="math-display">{html or self.encode(node["latex"])}'
                     f"{number}</div>")
    raise nodes.SkipNode


def setup(app: Any) -> dict[str, Any]:
    app.add_html_math_renderer("mathtext", (visit_math, None), (visit_displaymath, None))
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
