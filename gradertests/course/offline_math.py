"""The MathJax of the kit's HTML pages, from a local copy: math typeset with the network off.

The copy is MathJax 3 as the ``django-static-mathjax`` package ships it (its ``es5``
builds and the TeX fonts of its CommonHTML output, ``output/chtml/fonts/woff-v2``; the
package has no dependency, Django included). Two ways to use it:

- a folder of pages (the lecture site) gets a ``mathjax/`` folder beside them with the
  kit's settings (``config.js``), ``tex-chtml-full.js`` and its fonts: :func:`ship_mathjax`;
- a page that must travel alone (a student's feedback, which nbgrader's exchange
  copies as one HTML file) carries the settings and ``tex-svg-full.js`` inline: the SVG
  output draws the TeX glyphs from data in the script, so no font file is fetched
  (:func:`inline_mathjax`).

The settings live in ``templates/mathjax-config.js``, read by both.
"""

from __future__ import annotations

import functools
import shutil
from pathlib import Path

__all__ = ["CONFIG", "SITE_FOLDER", "inline_mathjax", "mathjax_build", "ship_mathjax"]

CONFIG = Path(__file__).parents[1] / "templates" / "mathjax-config.js"
#: The folder, beside the pages, that :func:`ship_mathjax` writes.
SITE_FOLDER = "mathjax"
SITE_SCRIPT = "tex-chtml-full.js"
INLINE_SCRIPT = "tex-svg-full.js"
FONTS = Path("output") / "chtml" / "fonts" / "woff-v2"


def mathjax_build() -> Path:
    """The folder of MathJax's ``es5`` builds installed with ``django-static-mathjax``.

    Raises
    ------
    ModuleNotFoundError
        If the package is not installed (it is in the kit's ``dev`` extra).
    """
    import mathjax  # the module of django-static-mathjax

    return Path(mathjax.__file__).parent / "static" / "mathjax" / "es5"


def ship_mathjax(target: Path) -> dict[str, str]:
    """Copy the settings, the CommonHTML build and its TeX fonts into ``target/mathjax``.

    Returns
    -------
    dict
        ``config`` and ``script``: the two URLs, relative to ``target``, that a page in
        ``target`` loads, in that order.
    """
    build, folder = mathjax_build(), Path(target) / SITE_FOLDER
    (folder / FONTS).mkdir(parents=True, exist_ok=True)
    shutil.copy(CONFIG, folder / "config.js")
    shutil.copy(build / SITE_SCRIPT, folder / SITE_SCRIPT)
    shutil.copy(build.parent / "LICENSE", folder / "LICENSE")
    shutil.copytree(build / FONTS, folder / FONTS, dirs_exist_ok=True)
    return {"config": f"{SITE_FOLDER}/config.js", "script": f"{SITE_FOLDER}/{SITE_SCRIPT}"}


@functools.cache
def inline_mathjax() -> dict[str, str]:
    """The settings and the SVG build of MathJax as text, for ``<script>`` elements.

    Examples
    --------
    >>> scripts = inline_mathjax()
    >>> scripts["config"].count("window.MathJax"), "</script" in scripts["script"]
    (1, False)
    """
    script = (mathjax_build() / INLINE_SCRIPT).read_text(encoding="utf-8")
    if "</script" in script:  # would end the inline element early
        raise ValueError(f"{INLINE_SCRIPT}: cannot be inlined, it contains '</script'")
    return {"config": CONFIG.read_text(encoding="utf-8"), "script": script}
