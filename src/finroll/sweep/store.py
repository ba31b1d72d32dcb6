"""The results store: rows written as they finish, read back for resume and summary.

Layout of ``DIR/runs/``::

    _journal-000003.jsonl         rows finished since the last part, one line each
                                  (``CRC32 JSON``), appended with flush + fsync
    part-000001-<sha256>.parquet  earlier batches (``.csv`` where pyarrow is absent); the
    part-000002-<sha256>.parquet  name carries the first 16 hex digits of the file's SHA-256
    .lock                         held (flock) while a campaign writes here
    _in_flight.jsonl              ``--workers 0``: the failed row of the run in flight, stored
                                  at the next opening if the process died during the run
    _quarantine/                  files that could not be read, moved aside

A row is durable once its journal line is synced, so a campaign killed at any point loses no
finished run; a last line torn by the kill is ignored. Every ``batch_rows`` rows, and on
close, journal ``g`` is written as part ``g`` (a synced temporary file renamed into place,
the folder synced: a part is whole or absent) and only then deleted.

Opening the store checks everything before it trusts it: a part whose bytes do not match
its checksum, that has no checksum in its name (a part of an older finroll: nothing tells a
rewritten one), that does not decode or holds a row that is not a result row, a journal
line that is not valid (garbage bytes, a failed CRC, a JSON object that is not a result row:
:func:`~finroll.sweep.journal.row_problem`), and any file that is not the store's
(``part-abc.parquet``, a symbolic link) are moved to ``_quarantine/`` with a
:class:`StoreWarning`; their runs are simply missing and run again. A journal left by a
kill becomes its part unless a valid part of the same generation already holds every one of
its rows; a key the journal holds twice is written once (its last line). So a row that
reached a journal is never lost, and each key is stored once. The one exception is
deliberate: a run re-run with ``retry_failed`` stores a new row that supersedes the failed
one, and readers keep the last
row of each key. A stored number that is NaN or infinite is stored as null (standard JSON).
"""

from __future__ import annotations

import contextlib
import os
import re
import secrets
import warnings
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from finroll.errors import FinrollError
from finroll.io import atomic_write_bytes, fsync_folder, open_append
from finroll.sweep.journal import clean_row, journal_line, parse_journal, row_problem
from finroll.sweep.tables import (
    CorruptTableError,
    decode_table,
    default_format,
    encode_table,
    have_pyarrow,
    read_table,
    write_table,
)

__all__ = [
    "ResultStore",
    "StoreWarning",
    "clean_row",
    "default_format",
    "have_pyarrow",
    "journal_line",
    "parse_journal",
    "read_table",
    "write_table",
]

_PART = re.compile(r"part-(\d{6,})(?:-([0-9a-f]{16}))?\.(parquet|csv)")
_JOURNAL = re.compile(r"_journal-(\d{6,})\.jsonl")
_TEMPORARY = re.compile(r"\..+\.[0-9a-f]{12}\.tmp")  # io.atomic_write_bytes's, left by a kill
QUARANTINE = "_quarantine"
IN_FLIGHT = "_in_flight.jsonl"  # the failed rows of the runs in flight in this process


class StoreWarning(UserWarning):
    """A file of the store could not be read and was moved to ``_quarantine/``."""


def _keep_last(rows: Iterable[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    out: dict[str, dict[str, Any]] = {}
    for r in rows:
        out.pop(r["key"], None)
        out[r["key"]] = r
    return out


def _digest(data: bytes) -> str:
    import hashlib

    return hashlib.sha256(data).hexdigest()[:16]


class ResultStore:
    """Append-only store of result rows under ``root`` (see the module docstring).

    Parameters
    ----------
    root : Path
        The ``runs`` folder; created if missing.
    fmt : {"parquet", "csv"}, optional
        Format of new part files; default :func:`default_format`.
    batch_rows : int
        Rows per part file.
    readonly : bool
        Only read (parts and journals as they are): no lock, no recovery, no writing; for
        looking at a store while a campaign writes it. Unreadable parts are skipped.

    Raises
    ------
    FinrollError
        When another process holds the store, the folder cannot be written, or the parts
        need pyarrow and it is missing.
    """

    def __init__(
        self, root: Path, fmt: str | None = None, batch_rows: int = 200, readonly: bool = False
    ) -> None:
        self.root = Path(root)
        self._journal: Any = None
        if readonly:
            self._readonly_open()
            return
        self.fmt = fmt or default_format()
        if self.fmt not in ("parquet", "csv"):
            raise FinrollError(f"format {self.fmt!r}: must be 'parquet' or 'csv'")
        if self.fmt == "parquet" and not have_pyarrow():
            raise FinrollError("format 'parquet' needs pyarrow (pip install pyarrow)")
        self.batch_rows = max(1, int(batch_rows))
        try:
            self.root.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise FinrollError(f"{self.root}: cannot make the folder: {exc.strerror}") from None
        self._lock = self._acquire()
        try:
            parts = self._recover()
        except BaseException:
            self._lock.close()
            raise
        self._stored = _keep_last(row for _, rows in parts for row in rows)
        self._pending: list[dict[str, Any]] = []
        self._gen = max((g for g, _ in parts), default=0) + 1
        self._journal = open_append(self._journal_path(self._gen))
        self._settle_in_flight()

    # Opening -----------------------------------------------------------------------------
    def _readonly_open(self) -> None:
        parts: list[tuple[int, list[dict[str, Any]]]] = []
        journals = []
        for entry in sorted(os.listdir(self.root)) if self.root.is_dir() else []:
            path = self.root / entry
            if (m := _PART.fullmatch(entry)) and path.is_file() and not path.is_symlink():
                try:
                    parts.append((int(m[1]), self._read_part(path)))
                except CorruptTableError as exc:
                    warnings.warn(f"{exc}; skipped", StoreWarning, stacklevel=3)
            elif (m := _JOURNAL.fullmatch(entry)) and path.is_file() and not path.is_symlink():
                journals.append((int(m[1]), path))
        done = {g for g, _ in parts}
        rows = [row for _, rs in sorted(parts, key=lambda p: p[0]) for row in rs]
        for gen, path in sorted(journals):
            if gen not in done:
                with contextlib.suppress(FileNotFoundError):  # moved to a part meanwhile
                    rows += parse_journal(_read_bytes(path))[0]
        self._stored, self._pending = _keep_last(rows), []

    def _acquire(self) -> Any:
        fh = open_append(self.root / ".lock")
        try:
            import fcntl
        except ImportError:  # pragma: no cover - Windows: no advisory lock
            return fh
        try:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            fh.close()
            raise FinrollError(f"{self.root}: another finroll sweep is writing here") from None
        return fh

    def _quarantine(self, path: Path, reason: str) -> None:
        """Move ``path`` into ``_quarantine/`` (a link is moved, never followed) and warn."""
        folder = self.root / QUARANTINE
        if os.path.lexists(folder) and not _real_dir(folder):  # a stray under its name
            aside = self.root / f".{QUARANTINE}.{secrets.token_hex(4)}"
            os.rename(folder, aside)
            folder.mkdir()
            os.rename(aside, folder / QUARANTINE)
            warnings.warn(
                f"{folder}: not a folder; moved to {folder / QUARANTINE}",
                StoreWarning,
                stacklevel=4,
            )
            if path == folder:
                return
        folder.mkdir(exist_ok=True)
        dest = folder / path.name
        while os.path.lexists(dest):
            dest = folder / f"{path.name}.{secrets.token_hex(4)}"
        os.rename(path, dest)
        fsync_folder(self.root)
        warnings.warn(f"{path}: {reason}; moved to {dest}", StoreWarning, stacklevel=4)

    def _read_part(self, path: Path) -> list[dict[str, Any]]:
        m = _PART.fullmatch(path.name)
        assert m is not None
        if m[2] is None:  # nothing to check it against: a rewritten file would be trusted
            raise CorruptTableError(f"{path}: no checksum in its name (a part of an older finroll)")
        data = _read_bytes(path)
        if _digest(data) != m[2]:
            raise CorruptTableError(f"{path}: its content does not match its checksum")
        rows = decode_table(data, m[3], str(path), keyed=True)
        for i, row in enumerate(rows):
            problem = row_problem(row)
            if problem is not None:
                raise CorruptTableError(f"{path}: row {i} is not a result row ({problem})")
        return rows

    def _recover(self) -> list[tuple[int, list[dict[str, Any]]]]:
        """Check every file, quarantine what cannot be read, turn journals into parts.

        Returns the valid parts as ``(generation, rows)`` in generation order.
        """
        parts: dict[int, list[tuple[Path, list[dict[str, Any]]]]] = {}
        journals: list[tuple[int, Path]] = []
        for entry in sorted(os.listdir(self.root)):
            path = self.root / entry
            regular = path.is_file() and not path.is_symlink()
            if (entry in (".lock", IN_FLIGHT) and regular) or (
                entry == QUARANTINE and _real_dir(path)
            ):
                continue
            if _TEMPORARY.fullmatch(entry) and regular:
                path.unlink()  # a write that a kill interrupted: never renamed, never used
                continue
            part, journal = _PART.fullmatch(entry), _JOURNAL.fullmatch(entry)
            if not regular or not (part or journal):
                self._quarantine(path, "not a file of the store")
            elif journal:
                journals.append((int(journal[1]), path))
            else:
                assert part is not None  # a regular file that is no journal
                try:
                    rows = self._read_part(path)
                except CorruptTableError as exc:
                    why = str(exc).removeprefix(f"{path}: ")
                    self._quarantine(path, f"{why}; its runs will run again")
                    continue
                parts.setdefault(int(part[1]), []).append((path, rows))
        for gen, path in sorted(journals):
            rows, bad = parse_journal(_read_bytes(path))
            held = {r["key"] for _, rs in parts.get(gen, []) for r in rs}
            if rows and not {r["key"] for r in rows} <= held:
                older = parts.pop(gen, [])
                # a line written twice (or a key of the older part again) is stored once
                merged = list(_keep_last([r for _, rs in older for r in rs] + rows).values())
                new = self._write_part(gen, merged)
                parts[gen] = [(new, merged)]
                for old, _ in older:
                    if old != new:
                        old.unlink()
            if bad:
                kept = f"{len(rows)} good rows kept"
                self._quarantine(path, f"{bad} unreadable line(s) (they will run again), {kept}")
            else:
                path.unlink()
                fsync_folder(self.root)
        return [(g, rows) for g in sorted(parts) for _, rows in parts[g]]

    def _journal_path(self, gen: int) -> Path:
        return self.root / f"_journal-{gen:06d}.jsonl"

    def _write_part(self, gen: int, rows: list[dict[str, Any]]) -> Path:
        data = encode_table(rows, self.fmt)
        path = self.root / f"part-{gen:06d}-{_digest(data)}.{self.fmt}"
        atomic_write_bytes(path, data, follow_symlinks=False)  # synced, and so is the folder
        return path

    # Runs in flight in this process (``--workers 0``) ---------------------------------------
    def set_in_flight(self, rows: list[dict[str, Any]] | None) -> None:
        """Record the rows to store if this process dies during the runs they are of.

        A run in this process (``--workers 0``) that crashes it (a segfault in a solver)
        takes the process with it. Before each such run the campaign leaves here the failed
        row the run gets in that case (written whole and synced); the next opening of the
        store appends it unless the run's own row got stored, so a crash costs that run
        only, and a resume does not run it into the crash again. None: nothing in flight.
        """
        path = self.root / IN_FLIGHT
        if not rows:
            with contextlib.suppress(FileNotFoundError):
                path.unlink()
            return
        text = "".join(journal_line(clean_row(r)) for r in rows)
        atomic_write_bytes(path, text.encode("utf-8"), follow_symlinks=False)

    def _settle_in_flight(self) -> None:
        path = self.root / IN_FLIGHT
        if not path.is_file() or path.is_symlink():
            return
        rows, _ = parse_journal(_read_bytes(path))
        for row in rows:
            if row["key"] not in self._stored and row["key"] not in _keep_last(self._pending):
                warnings.warn(
                    f"{row['controller']} ({row['key']}): was running in the campaign process "
                    "when it died (a crash in the run?); stored as failed, --retry-failed runs "
                    "it again",
                    StoreWarning,
                    stacklevel=3,
                )
                self.append(row)
        path.unlink()
        fsync_folder(self.root)

    # Writing -----------------------------------------------------------------------------
    def rows(self) -> dict[str, dict[str, Any]]:
        """Every stored row by key (the last row of a key wins)."""
        return {**self._stored, **_keep_last(self._pending)}

    def append(self, row: dict[str, Any]) -> None:
        """Store one row durably (journal line, flush, fsync); a full batch becomes a part.

        Numbers are stored as plain values, NaN and infinity as None (:func:`clean_row`).
        """
        if self._journal is None:
            raise FinrollError(f"{self.root}: the store was opened read-only")
        row = clean_row(row)
        self._journal.write(journal_line(row))
        self._journal.flush()
        os.fsync(self._journal.fileno())
        self._pending.append(row)
        if len(self._pending) >= self.batch_rows:
            self.flush()

    def flush(self) -> None:
        """Write the journal's rows as the next part file and start a new journal."""
        if not self._pending or self._journal is None:
            return
        rows = list(_keep_last(self._pending).values())  # each key once, the last row
        self._write_part(self._gen, rows)  # durable before the journal goes
        self._journal.close()
        self._journal_path(self._gen).unlink()
        fsync_folder(self.root)
        self._stored.update(_keep_last(self._pending))
        self._pending = []
        self._gen += 1
        self._journal = open_append(self._journal_path(self._gen))

    def close(self) -> None:
        """Flush, remove the empty journal and release the lock."""
        if self._journal is None or self._journal.closed:
            return
        try:
            self.flush()
            self.set_in_flight(None)
        finally:
            self._journal.close()
            path = self._journal_path(self._gen)
            if path.exists() and not path.is_symlink() and path.stat().st_size == 0:
                path.unlink()
            self._lock.close()

    def __enter__(self) -> ResultStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _real_dir(path: Path) -> bool:
    return path.is_dir() and not path.is_symlink()


def _read_bytes(path: Path) -> bytes:
    try:
        return path.read_bytes()
    except FileNotFoundError:
        raise
    except OSError as exc:
        raise FinrollError(f"{path}: cannot read: {exc.strerror or exc}") from None
