"""Sphinx extension: the live browser page inside the docs site.

``live_demo_writer`` (conf.py) names the package function that writes the offline live
page into a directory, ``"module:function"`` with ``function(out_dir: Path)`` writing
``out_dir/index.html`` and its assets. When it is set, the html build calls it into
``_build/html/live/`` and the ``{live-demo}`` directive shows the page in a frame with a
link; when it is None the directive says the page is not part of this build. A set but
broken writer is an error, so ``-W`` builds never hide it.
"""

from __future__ import annotations

import importlib
from pathlib import Path
from typing import Any

from docutils import nodes
from docutils.parsers.rst import Directive

OUT = "live"


def writer(app: Any) -> Any:
    """The configured writer function, or None."""
    name = app.config.live_demo_writer
    if not name:
        return None
    module, _, function = name.partition(":")
    return getattr(importlib.import_module(module), function)


class LiveDemo(Directive):
    def run(self) -> list[nodes.Node]:
        app = self.state.document.settings.env.app
        if writer(app) is None:
            text = ("The live page (the robot simulated in the browser with the exported "
                    "model and controllers) is not part of this build yet.")
            return [nodes.paragraph(text=text)]
        depth = self.state.document.settings.env.docname.count("/")
        src = "../" * depth + f"{OUT}/index.html"
        html = (f'<p><a href="{src}">Open the live page on its own</a>.</p>'
                f'<iframe src="{src}" title="diffdrive-gym live" '
                'style="width: 100%; height: 720px; border: 1px solid #ddd"></iframe>')
        return [nodes.raw("", html, format="html")]


def _build_finished(app: Any, exception: Exception | None) -> None:
    function = writer(app)
    if exception is None and function is not None and app.builder.format == "html":
        function(Path(app.outdir) / OUT)


def setup(app: Any) -> dict[str, Any]:
    app.add_config_value("live_demo_writer", None, "html", types=[str, type(None)])
    app.add_directive("live-demo", LiveDemo)
    app.connect("build-finished", _build_finished)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
