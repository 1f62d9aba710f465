"""Sphinx extension: the built site loads nothing from the network.

After an html build, every page is scanned for ``<script src=...>`` and ``<link
href=...>`` (stylesheets, fonts, icons) and for ``<img src=...>`` pointing at an http(s)
URL; each one is a warning, so a ``-W`` build fails on a theme or extension that would
fetch assets from a CDN. Links the reader may follow (``<a href>``) are not assets and
are allowed.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

from sphinx.util import logging

logger = logging.getLogger(__name__)

ASSET = re.compile(r"<(script|link|img|iframe)\b[^>]*?\b(src|href)\s*=\s*[\"']"
                   r"((?:https?:)?//[^\"']+)", re.I)


def remote_assets(html: str) -> list[str]:
    """Every remote URL that ``html`` would load as an asset."""
    return [match.group(3) for match in ASSET.finditer(html)]


def check(outdir: Path) -> dict[str, list[str]]:
    """page (relative path) -> its remote assets, for every page under ``outdir``."""
    found = {}
    for page in sorted(outdir.rglob("*.html")):
        urls = remote_assets(page.read_text(errors="replace"))
        if urls:
            found[str(page.relative_to(outdir))] = urls
    return found


def _build_finished(app: Any, exception: Exception | None) -> None:
    if exception is not None or app.builder.format != "html":
        return
    for page, urls in check(Path(app.outdir)).items():
        logger.warning("%s loads remote assets (the site must work offline): %s", page,
                       ", ".join(sorted(set(urls))))


def setup(app: Any) -> dict[str, Any]:
    app.connect("build-finished", _build_finished)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
