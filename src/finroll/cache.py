"""finroll's user cache folder: compiled CasADi functions and downloaded solver sources.

What is kept here can always be made again (it is a cache): each entry is named by a hash of
what it was made from, so a changed problem or tool gets a new entry and never a stale one.
The folder is ``$FINROLL_CACHE_DIR`` when set, else the platform's user cache folder
(``platformdirs.user_cache_dir("finroll")``: ``$XDG_CACHE_HOME/finroll`` or
``~/.cache/finroll`` on Linux). Folders are made private (mode 0700): a shared library loaded
from here is code this user's process runs, so no other user may be able to write into it.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Iterable
from pathlib import Path

__all__ = ["CACHE_ENV", "cache_dir", "content_key", "private_folder"]

#: Environment variable that overrides the cache folder.
CACHE_ENV = "FINROLL_CACHE_DIR"


def cache_dir() -> Path:
    """The cache folder (not created)."""
    env = os.environ.get(CACHE_ENV)
    if env:
        return Path(env)
    import platformdirs

    return Path(platformdirs.user_cache_dir("finroll", appauthor=False))


def private_folder(*parts: str) -> Path:
    """``cache_dir() / parts...``, made with mode 0700 where it is new.

    Raises
    ------
    OSError
        When the folder cannot be made, or exists but belongs to another user or is writable
        by others (nothing is loaded from such a folder).
    """
    folder = cache_dir().joinpath(*parts)
    folder.mkdir(mode=0o700, parents=True, exist_ok=True)
    if hasattr(os, "getuid"):  # POSIX: refuse a folder others could plant files in
        st = folder.stat()
        if st.st_uid != os.getuid() or st.st_mode & 0o022:
            raise OSError(f"cache folder {folder} is not private to this user")
    return folder


def content_key(parts: Iterable[str | bytes]) -> str:
    """A hex SHA-256 of the given parts (each length-prefixed, so boundaries count)."""
    h = hashlib.sha256()
    for part in parts:
        data = part.encode("utf-8") if isinstance(part, str) else part
        h.update(len(data).to_bytes(8, "little"))
        h.update(data)
    return h.hexdigest()
