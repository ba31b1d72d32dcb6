"""Fault injection on the sweep store (issue 11, item 9): a kill at every file-system step,
and every file of ``runs/`` emptied, truncated, garbled or joined by strays, then resumed.

Invariants checked after each fault: opening the store never raises; a row that was
acknowledged (its ``append`` returned) before a kill is there, unchanged; a row read back is
never altered (it is the row that was written, or it is missing and runs again); strays and
unreadable files are moved to ``_quarantine/`` with a warning; completing the campaign leaves
every key exactly once. The figures: ``test_a_kill_at_every_step_loses_nothing`` tries every
kill point of 8 rows in batches of 3 (and a second kill at every step of the recovery that
follows each), ``test_every_file_corrupted_every_way`` 4 modes x each file x 2 formats, and
the hypothesis test ``max_examples`` random fault combinations. A real campaign killed with
SIGKILL, then given the reported zero-length part and a garbled journal, is in
``tests/test_sweep.py::test_killed_campaign_resumes_to_exactly_one_row_per_run``.
"""

from __future__ import annotations

import contextlib
import math
import os
import random
import shutil
import warnings
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from finroll.sweep.store import (
    QUARANTINE,
    ResultStore,
    StoreWarning,
    have_pyarrow,
    parse_journal,
    write_table,
)
from finroll.sweep.tables import read_table
from result_rows import result_row

ROOT = Path(__file__).resolve().parents[1]
FORMATS = [
    "csv",
    pytest.param(
        "parquet", marks=pytest.mark.skipif(not have_pyarrow(), reason="pyarrow not installed")
    ),
]
ROWS = [
    result_row(
        f"k{i:02d}",
        controller="pid",
        seed=i,
        x=i / 7,
        y=-i * 1e-3,
        status="ok" if i % 4 else "failed",
        error_message="" if i % 4 else "boom",
    )
    for i in range(8)
]
BY_KEY = {r["key"]: r for r in ROWS}
#: The file-system calls a kill can fall between.
FS_CALLS = ("open", "write", "fsync", "replace", "rename", "unlink", "mkdir")


class Killed(BaseException):
    """The process is dead: this and every later file-system call fails."""


@contextlib.contextmanager
def kill_at(k: int):
    """Kill the process at the ``k``-th file-system call: it and every later one raise."""
    calls = [0]
    real = {name: getattr(os, name) for name in FS_CALLS}

    def make(name):
        def call(*args, **kwargs):
            calls[0] += 1
            if calls[0] >= k:
                raise Killed(name)
            return real[name](*args, **kwargs)

        return call

    for name in FS_CALLS:
        setattr(os, name, make(name))
    try:
        yield calls
    finally:
        for name, fn in real.items():
            setattr(os, name, fn)


_LOCKS: list = []


@pytest.fixture(autouse=True)
def _track_locks(monkeypatch, request):
    """Record each lock a store takes, so a simulated kill can release it as the kernel would.

    In-process tests also skip the disk flush of ``fsync`` (still a kill point): a killed
    process's writes stay in the page cache; only a power loss needs the flush.
    """
    if "campaign" not in request.node.name:
        monkeypatch.setattr(os, "fsync", lambda fd: None)
    real = ResultStore._acquire

    def acquire(self):
        fh = real(self)
        _LOCKS.append(fh)
        return fh

    monkeypatch.setattr(ResultStore, "_acquire", acquire)
    yield
    _release_locks()


def _release_locks() -> None:
    while _LOCKS:
        with contextlib.suppress(OSError):
            _LOCKS.pop().close()


def _abandon(store: ResultStore) -> None:
    """What a kill leaves: open files closed by the kernel, no clean-up of the store's."""
    for fh in (getattr(store, "_journal", None), getattr(store, "_lock", None)):
        if fh is not None:
            with contextlib.suppress(OSError):
                fh.close()


def _open(root: Path, fmt: str, **kw) -> tuple[ResultStore, list[str]]:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        store = ResultStore(root, fmt, **kw)
    return store, [str(w.message) for w in caught if issubclass(w.category, StoreWarning)]


def _same(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float):
        return a == b or (math.isnan(a) and math.isnan(b))
    return a == b


def _unaltered(row: dict) -> bool:
    want = BY_KEY[row["key"]]
    return all(_same(row.get(c), v) for c, v in want.items())


def _raw_keys(root: Path) -> list[str]:
    keys = [r["key"] for p in sorted(root.glob("part-*")) for r in read_table(p)]
    for j in root.glob("_journal-*.jsonl"):
        keys += [r["key"] for r in parse_journal(j.read_bytes())[0]]
    return keys


def _complete(root: Path, fmt: str) -> None:
    """Resume: store the missing rows, close; then every key is stored exactly once."""
    store, found = _open(root, fmt, batch_rows=3)
    assert not found, found  # nothing left to quarantine after a first recovery
    for row in ROWS:
        if row["key"] not in store.rows():
            store.append(row)
    store.close()
    keys = _raw_keys(root)
    assert sorted(keys) == sorted(BY_KEY), keys  # exactly once, in the raw files too
    again = ResultStore(root, fmt, readonly=True).rows()
    assert all(_unaltered(r) for r in again.values())


def _write_rows(root: Path, fmt: str, acked: list[str]) -> None:
    store = ResultStore(root, fmt, batch_rows=3)
    try:
        for row in ROWS:
            store.append(row)
            acked.append(row["key"])
        store.close()
    except Killed:
        _abandon(store)
        raise


# Kills --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("fmt", FORMATS)
def test_a_kill_at_every_step_loses_nothing(tmp_path, fmt):
    points = 0
    for k in range(1, 500):
        root = tmp_path / f"k{k}" / "runs"
        acked: list[str] = []
        with kill_at(k):
            try:
                _write_rows(root, fmt, acked)
                finished = True
            except Killed:
                finished = False
        _release_locks()
        points += not finished
        if root.exists():
            # a second kill at every step of the recovery of this state (the first steps for
            # Parquet: the store's steps do not depend on the format, and Parquet is slower)
            for j in range(1, 12 if fmt == "csv" else 4):
                copy = tmp_path / f"k{k}j{j}" / "runs"
                shutil.copytree(root, copy, symlinks=True)
                with kill_at(j), contextlib.suppress(Killed):
                    ResultStore(copy, fmt).close()
                _release_locks()
                _check_after_kill(copy, fmt, acked)
            _check_after_kill(root, fmt, acked)
        if finished:
            break
    assert points > 20  # every step of 8 appends, 3 flushes and a close was a kill point


def _check_after_kill(root: Path, fmt: str, acked: list[str]) -> None:
    store, found = _open(root, fmt)
    rows = store.rows()
    store.close()
    assert not found, found  # a kill never leaves a file that needs quarantine
    assert set(acked) <= set(rows), sorted(set(acked) - set(rows))  # acknowledged: kept
    assert all(_unaltered(r) for r in rows.values())
    _complete(root, fmt)


# Corruption ---------------------------------------------------------------------------------------
def _killed_store(root: Path, fmt: str) -> dict[str, list[str]]:
    """Two parts and a journal of 2 rows, as a kill leaves them; the keys in each file."""
    store = ResultStore(root, fmt, batch_rows=3)
    for row in ROWS:
        store.append(row)
    _abandon(store)
    files = {}
    for p in sorted(root.iterdir()):
        if p.name.startswith(("part-", "_journal-")):
            data = p.read_bytes()
            keys = [
                r["key"]
                for r in (parse_journal(data)[0] if p.suffix == ".jsonl" else read_table(p))
            ]
            files[p.name] = keys
    assert sorted(len(v) for v in files.values()) == [2, 3, 3]
    return files


def _corrupt(path: Path, mode: str, rng: random.Random) -> None:
    data = path.read_bytes()
    if len(data) < 2 and mode in ("truncate", "garble"):  # nothing left to cut or flip
        mode = "random"
    if mode == "empty":
        path.write_bytes(b"")
    elif mode == "truncate":
        path.write_bytes(data[: rng.randrange(1, len(data))])
    elif mode == "garble":
        buf = bytearray(data)
        for _ in range(rng.randint(1, 4)):
            i = rng.randrange(len(buf))
            buf[i] ^= rng.randrange(1, 256)
        path.write_bytes(bytes(buf))
    elif mode == "random":
        path.write_bytes(rng.randbytes(rng.randint(1, 300)))
    else:  # pragma: no cover
        raise ValueError(mode)


def _check_after_corruption(
    root: Path, fmt: str, files: dict[str, list[str]], touched: set[str]
) -> list[str]:
    store, found = _open(root, fmt)
    rows = store.rows()
    store.close()
    for name, keys in files.items():
        if name not in touched:
            assert set(keys) <= set(rows), (name, sorted(set(keys) - set(rows)))
    assert all(_unaltered(r) for r in rows.values())  # never a row with wrong values
    _complete(root, fmt)
    return found


@pytest.mark.parametrize("fmt", FORMATS)
@pytest.mark.parametrize("mode", ["empty", "truncate", "garble", "random"])
def test_every_file_corrupted_every_way(tmp_path, fmt, mode):
    rng = random.Random(f"{fmt}-{mode}")
    for which in range(3):
        root = tmp_path / f"f{which}" / "runs"
        files = _killed_store(root, fmt)
        name = sorted(files)[which]
        _corrupt(root / name, mode, rng)
        found = _check_after_corruption(root, fmt, files, {name})
        if name.startswith("part-"):  # a part that changed at all fails its checksum
            assert len(found) == 1 and name in found[0] and "moved to" in found[0]
            assert (root / QUARANTINE / name).is_file()


@pytest.mark.parametrize("fmt", FORMATS)
def test_stray_files_are_quarantined_and_the_rest_kept(tmp_path, fmt):
    root = tmp_path / "runs"
    files = _killed_store(root, fmt)
    (root / "part-abc.parquet").write_bytes(b"PAR1 not really")
    (root / "part-000009.txt").write_text("x")
    (root / "notes").write_text("x")
    (root / "part-000005.csv").mkdir()
    (root / "part-000004-0123456789abcdef.csv").symlink_to("/etc/hostname")
    (root / "_journal-000007.jsonl").symlink_to(root / "notes")
    (root / QUARANTINE).write_text("a file where the quarantine folder goes")
    (root / ".part-000003.csv.0123456789ab.tmp").write_bytes(b"half")  # a write cut by a kill
    found = _check_after_corruption(root, fmt, files, set())
    assert len(found) == 7, found
    assert not (root / ".part-000003.csv.0123456789ab.tmp").exists()
    assert Path("/etc/hostname").exists()  # moved the link, not its target
    names = {p.name.split(".")[0] for p in (root / QUARANTINE).iterdir()}
    assert {"part-abc", "part-000009", "notes", "part-000005", "_journal-000007"} <= names


def test_a_zero_length_part_after_a_kill_keeps_its_journal_rows(tmp_path):
    """The reported case: SIGKILL while a part was written, then ``: > part``: the journal's
    rows survive (they were never deleted before the part was whole)."""
    fmt = "parquet" if have_pyarrow() else "csv"
    for k in range(1, 200):  # the kill point between the first part's rename and the unlink
        root, acked = tmp_path / f"try{k}" / "runs", []
        with kill_at(k), contextlib.suppress(Killed):
            _write_rows(root, fmt, acked)
        if list(root.glob("part-*")) and list(root.glob("_journal-000001.jsonl")):
            break
    else:  # pragma: no cover
        pytest.fail("no kill point between a part and its journal's deletion")
    [part] = root.glob("part-*")
    part.write_bytes(b"")
    store, found = _open(root, fmt)
    assert set(acked) <= set(store.rows()) and len(found) == 1
    store.close()


@settings(
    max_examples=40,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(
    faults=st.lists(
        st.tuples(
            st.integers(0, 2),
            st.sampled_from(["empty", "truncate", "garble", "random"]),
            st.integers(0, 2**32),
        ),
        min_size=1,
        max_size=3,
    )
)
def test_random_fault_combinations(tmp_path_factory, faults):
    fmt = "parquet" if have_pyarrow() else "csv"
    root = tmp_path_factory.mktemp("h") / "runs"
    files = _killed_store(root, fmt)
    touched = set()
    for which, mode, seed in faults:
        name = sorted(files)[which]
        _corrupt(root / name, mode, random.Random(seed))
        touched.add(name)
    _check_after_corruption(root, fmt, files, touched)


# Issue 19, items 7 and 13: a row is trusted for its shape, not its CRC; no part without a checksum
def _store_of_rows(root: Path, fmt: str) -> None:
    store = ResultStore(root, fmt, batch_rows=3)
    for row in ROWS:
        store.append(row)
    store.close()


@pytest.mark.parametrize("fmt", FORMATS)
@pytest.mark.parametrize(
    "line",
    [
        {"key": "k01"},  # the line: a valid CRC, nothing but a key
        {**ROWS[1], "status": "great"},
        {k: v for k, v in ROWS[1].items() if k != "controller"},
        {**ROWS[1], "rms_fin_deg": "3.0"},
        {**ROWS[1], "roll_reduction_pct": [1.0]},
        {**ROWS[1], "seed": -1},
        {**ROWS[1], "sea_state": True},
        {**ROWS[1], "heading_deg": None},
        {k: v for k, v in ROWS[1].items() if k != "msi_pct"},
    ],
    ids=[
        "key only",
        "status",
        "no controller",
        "metric text",
        "a list",
        "seed",
        "bool",
        "null",
        "ok without a metric",
    ],
)
def test_a_journal_line_with_a_valid_crc_but_no_row_is_never_trusted(tmp_path, fmt, line):
    from finroll.sweep.journal import journal_line

    root = tmp_path / "runs"
    _store_of_rows(root, fmt)
    (root / "_journal-000009.jsonl").write_text(journal_line(line))  # later: it would supersede
    store, found = _open(root, fmt)
    rows = store.rows()
    store.close()
    assert len(found) == 1 and "1 unreadable line(s)" in found[0], found
    assert set(rows) == set(BY_KEY) and all(_unaltered(r) for r in rows.values())
    assert list((root / QUARANTINE).glob("_journal-000009.jsonl"))


@pytest.mark.parametrize("fmt", FORMATS)
def test_a_part_without_a_checksum_in_its_name_is_quarantined(tmp_path, fmt):
    from finroll.sweep.tables import encode_table

    root = tmp_path / "runs"
    _store_of_rows(root, fmt)
    part = sorted(root.glob("part-000001-*"))[0]
    rows = read_table(part)
    rows[0] = {**rows[0], "x": 1000.0}  # a rewritten number: +1000 % in the issue
    part.unlink()
    (root / f"part-000001.{fmt}").write_bytes(encode_table(rows, fmt))  # no checksum to fail
    store, found = _open(root, fmt)
    got = store.rows()
    store.close()
    assert len(found) == 1 and "no checksum in its name" in found[0], found
    assert {r["key"] for r in rows}.isdisjoint(got)  # its runs will run again
    assert all(_unaltered(r) for r in got.values())
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        readonly = ResultStore(root, fmt, readonly=True).rows()
    assert not caught and set(readonly) == set(got)  # moved aside: the reader never sees it


@pytest.mark.parametrize("fmt", FORMATS)
def test_a_part_whose_checksum_matches_but_holds_no_row_is_quarantined(tmp_path, fmt):
    from finroll.sweep.store import _digest
    from finroll.sweep.tables import encode_table

    root = tmp_path / "runs"
    _store_of_rows(root, fmt)
    data = encode_table([{"key": "k01", "status": "ok"}], fmt)  # a later generation
    (root / f"part-000009-{_digest(data)}.{fmt}").write_bytes(data)
    store, found = _open(root, fmt)
    rows = store.rows()
    store.close()
    assert len(found) == 1 and "row 0 is not a result row" in found[0], found
    assert _unaltered(rows["k01"])


@pytest.mark.parametrize("fmt", FORMATS)
def test_a_journal_line_written_twice_is_stored_once(tmp_path, fmt):
    from finroll.sweep.journal import journal_line

    root = tmp_path / "runs"
    store = ResultStore(root, fmt, batch_rows=100)
    for row in ROWS[:3]:
        store.append(row)
    _abandon(store)
    journal = root / "_journal-000001.jsonl"
    with journal.open("a") as fh:  # the same line twice, and a key written again later
        fh.write(journal_line(ROWS[1]) + journal_line(ROWS[1]))
    ResultStore(root, fmt).close()  # recovery: the journal becomes part 1
    keys = _raw_keys(root)
    assert sorted(keys) == ["k00", "k01", "k02"], keys
    # and appended twice in one session: the part holds it once
    root2 = tmp_path / "runs2"
    store = ResultStore(root2, fmt, batch_rows=100)
    for row in (ROWS[0], ROWS[1], ROWS[1]):
        store.append(row)
    store.close()
    assert sorted(_raw_keys(root2)) == ["k00", "k01"]


@pytest.mark.parametrize("fmt", FORMATS)
def test_a_rewritten_part_that_still_decodes_fails_its_checksum(tmp_path, fmt):
    """Issue 19, item 6: a part rewritten as a valid table of valid rows (a number changed,
    e.g. a roll reduction of +1000 %) is caught by its checksum alone."""
    from finroll.sweep.tables import encode_table

    root = tmp_path / "runs"
    _store_of_rows(root, fmt)
    part = sorted(root.glob("part-000001-*"))[0]
    rows = read_table(part)
    rows[0] = {**rows[0], "roll_reduction_pct": 1000.0}
    part.write_bytes(encode_table(rows, fmt))  # same name, other content
    store, found = _open(root, fmt)
    got = store.rows()
    store.close()
    assert len(found) == 1 and "does not match its checksum" in found[0], found
    assert rows[0]["key"] not in got and all(_unaltered(r) for r in got.values())


# Issue 19, item 6: the tables module's survivors --------------------------------------------------
def test_table_values_round_trip_and_bad_tables_name_what_is_wrong():
    from finroll.sweep.tables import CorruptTableError, as_float, decode_table, encode_table

    assert math.isnan(as_float(None)) and as_float(2) == 2.0 and as_float(-1.5) == -1.5
    rows = [{"key": "a", "flag": True, "other": False, "n": 3, "x": 0.25, "s": "True!"}]
    assert decode_table(encode_table(rows, "csv"), "csv") == rows  # bools, ints, floats, text
    with pytest.raises(CorruptTableError, match=r"t\.csv: no valid header line"):
        decode_table(b"key,x,x\na,1,2\n", "csv", "t.csv")  # a column named twice
    with pytest.raises(CorruptTableError, match="line 3 has 1 fields, the header 2"):
        decode_table(b"key,x\na,1\nb\n", "csv", "t.csv")
    if have_pyarrow():
        with pytest.raises(CorruptTableError, match=r"t.parquet: not a readable Parquet file \("):
            decode_table(b"PAR1 not really", "parquet", "t.parquet")


@pytest.mark.parametrize(
    ("change", "why"),
    [
        ({"key": ""}, "key is not a name"),
        ({"key": 5}, "key is not a name"),
        ({"controller": 5}, "controller is not a name"),
        ({"controller_name": ""}, "controller_name is not a name"),
        ({"point": None}, "point is not a name"),
        ({"seed": -1}, "seed is not an integer >= 0 or null"),
        ({"seed": 1.5}, "seed is not an integer >= 0 or null"),
        ({"sea_state": True}, "sea_state is not an integer >= 0 or null"),
        ({"uncertainty": -1}, "uncertainty is not an integer >= 0"),
        ({"uncertainty": 1.5}, "uncertainty is not an integer >= 0"),
        ({"uncertainty": None}, "uncertainty is not an integer >= 0"),
        ({"Hs_m": "3"}, "Hs_m is not a number"),
        ({"heading_deg": None}, "heading_deg is not a number"),
        ({"speed_kn": float("inf")}, "speed_kn is not a number"),
        ({"GM_rel": True}, "GM_rel is not a number"),
        ({"status": "great"}, "status 'great' is not one of"),
        ({"status": None}, "status None is not one of"),
        ({"error_message": 3}, "error_message is not text"),
        ({"x": [1]}, "x is a list or an object"),
        ({"x": {"a": 1}}, "x is a list or an object"),
        ({"msi_pct": "1"}, "msi_pct is not a number"),
        ({"msi_pct": float("nan")}, "msi_pct is not a number"),
    ],
)
def test_row_problem_names_every_broken_rule(change, why):
    from finroll.sweep.journal import OK_METRICS, row_problem
    from finroll.sweep.plan import KEY_COLUMNS

    good = result_row("k1")
    assert row_problem(good) is None
    assert row_problem({**good, "seed": None, "sea_state": 4, "Hs_m": 2.5}) is None  # allowed
    assert row_problem({**good, "status": "failed", "msi_pct": "n/a"}) is None  # not ok: any
    assert row_problem({**good, "roll_reduction_pct": None}) is None  # null: no number
    problem = row_problem({**good, **change})
    assert problem is not None and problem.startswith(why), problem
    for column in (*KEY_COLUMNS, *OK_METRICS):
        missing = {k: v for k, v in good.items() if k != column}
        assert row_problem(missing) is not None, column
    assert row_problem([good]) == "not an object"
    assert row_problem({k: v for k, v in good.items() if k not in KEY_COLUMNS[:5]}) == (
        "no key, point, controller ..."
    )


def test_keyed_tables_need_a_key_in_every_row_and_paths_may_be_text(tmp_path):
    from finroll.sweep.tables import CorruptTableError, decode_table, encode_table

    for rows in ([{"key": "", "x": 1}], [{"x": 1}]):  # CSV reads a key as text
        with pytest.raises(CorruptTableError, match="row 0 has no key"):
            decode_table(encode_table(rows, "csv"), "csv", "t", keyed=True)
    path = tmp_path / "t.csv"
    path.write_bytes(encode_table([{"key": "a", "x": 1}], "csv"))
    assert read_table(str(path)) == [{"key": "a", "x": 1}]  # a str path, as a Path


def test_parse_journal_counts_bad_lines_but_not_a_torn_end_or_blank_lines():
    from finroll.sweep.journal import journal_line

    a, b = journal_line(ROWS[1]), journal_line(ROWS[2])
    assert parse_journal((a + b).encode()) == ([ROWS[1], ROWS[2]], 0)
    assert parse_journal((a + b[:-20]).encode()) == ([ROWS[1]], 0)  # torn by a kill
    assert parse_journal((a + "\n\n" + b).encode()) == ([ROWS[1], ROWS[2]], 0)  # blank lines
    assert parse_journal((a + "garbage\n" + b).encode()) == ([ROWS[1], ROWS[2]], 1)
    assert parse_journal((a + b + "garbage").encode()) == ([ROWS[1], ROWS[2]], 0)  # the end
    assert parse_journal(b"\xff\xfe\n" + a.encode()) == ([ROWS[1]], 1)  # not UTF-8
    assert parse_journal(b"") == ([], 0)


def test_a_journal_line_of_an_older_finroll_without_a_crc_is_read():
    import json

    line = json.dumps(ROWS[1]) + "\n"  # journals before the CRC: the JSON text alone
    assert parse_journal(line.encode()) == ([ROWS[1]], 0)


def test_write_table_takes_its_format_from_the_suffix(tmp_path):
    from finroll.sweep.tables import decode_table

    rows = [{"key": "a", "x": 1.5}]
    csv_path = write_table(tmp_path / "t.csv", rows)
    assert csv_path.read_bytes().startswith(b"key,x")  # CSV text
    if have_pyarrow():
        pq = write_table(tmp_path / "t.parquet", rows)
        assert pq.read_bytes()[:4] == b"PAR1" and decode_table(pq.read_bytes(), "parquet") == rows
    assert read_table(csv_path) == rows


def test_a_store_opened_with_its_defaults_writes_a_part_every_200_rows(tmp_path):
    from finroll.sweep.store import default_format

    store = ResultStore(tmp_path / "runs")
    assert store.fmt == default_format() and store.batch_rows == 200
    for i in range(200):
        store.append(result_row(f"k{i:03d}"))
    parts = list((tmp_path / "runs").glob("part-000001-*"))
    assert len(parts) == 1 and len(read_table(parts[0])) == 200  # written at the 200th row
    store.close()


def test_a_store_without_pyarrow_writes_csv_and_refuses_parquet(tmp_path, monkeypatch):
    import finroll.sweep.store as store_module
    from finroll.errors import FinrollError

    monkeypatch.setattr(store_module, "have_pyarrow", lambda: False)
    ResultStore(tmp_path / "a", "csv").close()  # CSV needs nothing
    with pytest.raises(FinrollError, match="format 'parquet' needs pyarrow"):
        ResultStore(tmp_path / "b", "parquet")


@pytest.mark.parametrize(("batch", "parts"), [(1, 3), (0, 3), (2, 2)])
def test_a_batch_of_one_row_or_less_writes_a_part_per_row(tmp_path, batch, parts):
    store = ResultStore(tmp_path / "runs", "csv", batch_rows=batch)
    for row in ROWS[:3]:
        store.append(row)
    written = len(list((tmp_path / "runs").glob("part-*")))
    store.close()
    assert written == parts - (1 if batch == 2 else 0)  # before close: every full batch
    assert len(list((tmp_path / "runs").glob("part-*"))) == parts  # close writes the rest
