"""Where ses-sim keeps what it computes once: never inside the installed package."""

from __future__ import annotations

import os
from pathlib import Path


def cache_dir() -> Path:
    """Where generated modules, fits and numba caches live (never inside the package).

    ``SES_SIM_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/ses-sim`` or ``~/.cache/ses-sim``.
    """
    env = os.environ.get("SES_SIM_CACHE_DIR")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "ses-sim"
