"""DAQP's C sources for an exported controller, from the sdist of the installed daqp.

DAQP (Arnström, Bemporad and Axehill 2022; MIT licence) is the QP solver of the exported
``mpc-qp`` and ``nmpc-rti``, as it is of ``mpc-qp`` in Python. Its wheel holds only the
compiled extension, its source distribution on PyPI holds the C sources (``csrc/src``,
``csrc/include``) and the licence. They are taken, in this order, from an sdist file the user
gives (``--daqp-sdist``), from the user cache folder (:mod:`finroll.cache`) where an earlier
export left them, or from the sdist of the installed daqp version downloaded once with pip
(``pip download daqp==VERSION --no-binary :all: --no-deps``) into that folder. The version is
that of the installed ``daqp`` package, so the exported solver is the one the Python
controller runs.
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import shutil
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

from finroll.cache import private_folder
from finroll.errors import FinrollError

__all__ = ["daqp_sources", "daqp_version"]

#: The files an extracted source tree must have (relative to its root).
_NEEDED = ("src/api.c", "src/daqp.c", "include/api.h", "LICENSE")
#: Where the sdist holds those that are not under ``csrc/``.
_IN_SDIST = {"LICENSE": "LICENSE"}


def daqp_version() -> str:
    """The installed daqp's version (``finroll[...]``'s QP solver of ``mpc-qp``)."""
    try:
        return importlib.metadata.version("daqp")
    except importlib.metadata.PackageNotFoundError:
        raise FinrollError("daqp is not installed: pip install daqp") from None


def _extract(sdist: Path, into: Path) -> None:
    """The C sources and the licence of a daqp sdist into ``into`` (``src``, ``include``)."""
    try:
        with tarfile.open(sdist) as tar:
            members = tar.getmembers()
            root = members[0].name.split("/", 1)[0] if members else ""
            wanted = {f"{root}/csrc/src", f"{root}/csrc/include", f"{root}/LICENSE"}
            chosen = [
                m
                for m in members
                if (m.isfile() and any(m.name == w or m.name.startswith(w + "/") for w in wanted))
            ]
            names = {m.name for m in chosen}
            missing = [n for n in _NEEDED if f"{root}/{_IN_SDIST.get(n, 'csrc/' + n)}" not in names]
            if missing:
                raise FinrollError(f"--daqp-sdist {sdist}: no {', '.join(missing)} in it")
            staging = Path(tempfile.mkdtemp(dir=into.parent))
            try:
                tar.extractall(staging, members=chosen, filter="data")
                base = staging / root
                (into / "src").mkdir(parents=True, exist_ok=True)
                for kind in ("src", "include"):
                    shutil.copytree(base / "csrc" / kind, into / kind, dirs_exist_ok=True)
                shutil.copy2(base / "LICENSE", into / "LICENSE")
            finally:
                shutil.rmtree(staging, ignore_errors=True)
    except (OSError, tarfile.TarError) as exc:
        raise FinrollError(f"--daqp-sdist {sdist}: not a daqp sdist ({exc})") from None
    missing = [n for n in _NEEDED if not (into / n).is_file()]
    if missing:
        raise FinrollError(f"--daqp-sdist {sdist}: no {', '.join(missing)} in it")


def _download(version: str, into: Path) -> Path:
    """Download the daqp sdist of ``version`` with pip into ``into``; its path."""
    cmd = [sys.executable, "-m", "pip", "download", f"daqp=={version}", "--no-binary", ":all:"]
    cmd += ["--no-deps", "--quiet", "--dest", str(into)]
    try:
        done = subprocess.run(cmd, capture_output=True, text=True, timeout=300, check=False)
        ok, reason = done.returncode == 0, (done.stderr.strip().splitlines() or ["no output"])[-1]
    except (OSError, subprocess.SubprocessError) as exc:
        ok, reason = False, str(exc)
    found = sorted(into.glob(f"daqp-{version}.tar.gz"))
    if not ok or not found:
        raise FinrollError(
            f"DAQP's C sources are needed and pip could not download daqp {version} ({reason}): "
            f"download it elsewhere (pip download daqp=={version} --no-binary :all: --no-deps) "
            "and give the file with --daqp-sdist"
        )
    return found[0]


def daqp_sources(sdist: str | Path | None = None) -> Path:
    """A folder with DAQP's ``src``, ``include`` and ``LICENSE`` (see the module docstring).

    Parameters
    ----------
    sdist : path, optional
        A daqp source distribution (``daqp-VERSION.tar.gz``) to take them from.

    Raises
    ------
    FinrollError
        One line: daqp missing, a bad sdist, or no sdist to be had.
    """
    version = daqp_version()
    folder = private_folder("daqp-sources", version)
    if sdist is None and all((folder / n).is_file() for n in _NEEDED):
        return folder
    if sdist is None:
        with tempfile.TemporaryDirectory() as tmp:
            _extract(_download(version, Path(tmp)), folder)
        return folder
    path = Path(sdist)
    if not path.is_file():
        raise FinrollError(f"--daqp-sdist {path}: no such file")
    digest = hashlib.sha256(path.read_bytes()).hexdigest()[:24]
    target = private_folder("daqp-sources", f"sdist-{digest}")
    if not all((target / n).is_file() for n in _NEEDED):
        _extract(path, target)
    return target
