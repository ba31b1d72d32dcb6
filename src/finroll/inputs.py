"""Input files read as data: regular files only, bounded in size, UTF-8, strict JSON or TOML.

Every file a user hands finroll that is not documented as code (``--fronts tune.json``,
``--weights tuned.toml``, a :class:`~finroll.plant.linearize.LinearModel` JSON) is read
through :func:`read_input_bytes`, which refuses before reading a byte what cannot be a data
file: a FIFO (reading it would wait for a writer forever), a device (``/dev/zero`` never
ends), a folder, a path that does not exist. A file larger than the limit is refused after
``limit + 1`` bytes, so memory stays bounded. :func:`load_json_input` and
:func:`load_toml_input` then decode UTF-8 and parse, every failure in one line naming the
file: strict JSON (``NaN`` and ``Infinity`` are not JSON), nesting too deep for the parser,
bytes that are not text. A path that is itself JSON or TOML text (a common slip: the
content pasted where the file name goes) is said to be so, without echoing it.
"""

from __future__ import annotations

import json
import os
import stat
import tomllib
from typing import Any

from finroll.errors import FinrollError

__all__ = [
    "MAX_INPUT_BYTES",
    "load_json_input",
    "load_toml_input",
    "parse_json_text",
    "read_input_bytes",
    "shown_path",
]

#: Largest input file read [bytes]. A ``finroll tune`` JSON of eight controllers with
#: 40-point fronts is about 100 kB; a tuned.toml or a linear model a few kB.
MAX_INPUT_BYTES = 10_000_000

_KINDS = (
    (stat.S_ISDIR, "a folder"),
    (stat.S_ISFIFO, "a FIFO (named pipe)"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISSOCK, "a socket"),
)


def shown_path(path: str | os.PathLike[str]) -> str:
    """``path`` as an error message shows it: one line, at most 80 characters."""
    text = os.fspath(path)
    if text.lstrip()[:1] in ("{", "["):
        return "(a path that is JSON or TOML text, not a file name)"
    text = text.encode("unicode_escape").decode("ascii")  # line breaks, NULs: visible, one line
    return text if len(text) <= 80 else f"{text[:77]}..."


def read_input_bytes(
    path: str | os.PathLike[str], what: str, limit: int = MAX_INPUT_BYTES
) -> bytes:
    """The bytes of the regular file ``path``; a one-line :class:`FinrollError` otherwise.

    Parameters
    ----------
    path : str or path
    what : str
        What the file is, for the message (e.g. ``"--fronts"``).
    limit : int
        Largest size accepted [bytes].
    """
    where = f"{what} {shown_path(path)}"
    try:
        # O_NONBLOCK: a FIFO opens at once (its type is then refused) instead of waiting
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_BINARY", 0))
    except (OSError, ValueError) as exc:  # missing, no permission, a NUL or a name too long
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        raise FinrollError(f"{where}: cannot read it ({reason})") from None
    try:
        mode = os.fstat(fd).st_mode
        kind = next((name for test, name in _KINDS if test(mode)), None)
        if kind is not None or not stat.S_ISREG(mode):
            raise FinrollError(f"{where}: is {kind or 'not a regular file'}, not a data file")
        chunks, size = [], 0
        while size <= limit:
            chunk = os.read(fd, min(1 << 20, limit + 1 - size))
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
    except OSError as exc:
        raise FinrollError(f"{where}: cannot read it ({exc.strerror or exc})") from None
    finally:
        os.close(fd)
    if size > limit:
        raise FinrollError(f"{where}: larger than {limit:,} bytes; not a {what} file")
    return b"".join(chunks)


def _text(data: bytes, where: str) -> str:
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise FinrollError(
            f"{where}: not UTF-8 text (byte {exc.start} is {data[exc.start : exc.start + 1]!r})"
        ) from None


def _no_constant(name: str) -> Any:
    raise ValueError(f"{name} is not a JSON number (write null)")


def parse_json_text(text: str, where: str) -> Any:
    """Strict JSON of ``text`` (no ``NaN``, ``Infinity``); every failure one line."""
    try:
        return json.loads(text, parse_constant=_no_constant)
    except RecursionError:
        raise FinrollError(f"{where}: JSON nested too deeply") from None
    except ValueError as exc:  # JSONDecodeError, or a constant refused above
        raise FinrollError(f"{where}: not valid JSON ({exc})") from None


def load_json_input(path: str | os.PathLike[str], what: str, limit: int = MAX_INPUT_BYTES) -> Any:
    """Parse the JSON file ``path`` (:func:`read_input_bytes`, UTF-8, strict JSON)."""
    where = f"{what} {shown_path(path)}"
    return parse_json_text(_text(read_input_bytes(path, what, limit), where), where)


def load_toml_input(
    path: str | os.PathLike[str], what: str, limit: int = MAX_INPUT_BYTES
) -> dict[str, Any]:
    """Parse the TOML file ``path`` (:func:`read_input_bytes`, UTF-8)."""
    where = f"{what} {shown_path(path)}"
    text = _text(read_input_bytes(path, what, limit), where)
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise FinrollError(f"{where}: not valid TOML ({exc})") from None
    except RecursionError:
        raise FinrollError(f"{where}: TOML nested too deeply") from None
