"""mkdocs hooks of the docs site (``hooks:`` in mkdocs.yml, found beside it).

``on_post_build`` copies MathJax 2 from the installed ``jupyter-server-mathjax`` package (the
``docs`` extra) into ``SITE/assets/mathjax``, so the equations render with nothing loaded from
another host; ``docs/javascripts/mathjax-config.js`` configures it.
"""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any

#: What the site needs of MathJax: the loader, the combined TeX/HTML-CSS configuration, the
#: jax it loads, its extensions and the STIX web fonts it ships.
_PARTS = ("MathJax.js", "LICENSE", "config", "extensions", "jax", "fonts", "localization/en")


def on_post_build(config: Any, **kwargs: Any) -> None:
    """Copy the MathJax files the site uses into ``site_dir/assets/mathjax``."""
    import jupyter_server_mathjax

    source = Path(jupyter_server_mathjax.__file__).parent / "static"
    target = Path(config["site_dir"]) / "assets" / "mathjax"
    for part in _PARTS:
        src, dst = source / part, target / part
        if src.is_dir():
            shutil.copytree(src, dst, dirs_exist_ok=True)
        elif src.is_file():
            dst.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dst)
