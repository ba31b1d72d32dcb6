"""What the command line checks before it simulates anything, each failure in one line.

:class:`OneLineParser` makes every argparse error one line (``finroll run: error: ...``, exit
2) instead of the usage block; :func:`positive_int` and :func:`positive_float` are argparse
types; :func:`check_output_dir` and :func:`check_output_file` make sure an output folder or
file can be written before minutes of simulation are spent on it.
"""

from __future__ import annotations

import argparse
import importlib
import math
import os
import stat
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any, NoReturn

from finroll.errors import FinrollError

__all__ = [
    "DefaultsFormatter",
    "LazyChoices",
    "OneLineParser",
    "UsageError",
    "check_output_dir",
    "check_output_file",
    "controller_list",
    "estimator_name",
    "estimator_option",
    "one_line",
    "positive_float",
    "positive_int",
]


class UsageError(FinrollError):
    """A command-line value that cannot work (exit 2)."""


#: What ``str.splitlines`` breaks at: escaped, so that a message stays one line.
_LINE_BREAKS = {ord(c): repr(c)[1:-1] for c in "\n\r\v\f\x1c\x1d\x1e\x85\u2028\u2029"}


def one_line(text: object) -> str:
    """``str(text)`` with every line break escaped (``\\n``): one line whatever it holds."""
    return str(text).strip().translate(_LINE_BREAKS)


class DefaultsFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """``--help`` with each option's default, where it has one its help does not state."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        if action.default in (None, False, argparse.SUPPRESS) or "default" in text:
            return text
        return super()._get_help_string(action) or text


class LazyChoices:
    """Choices that ``--help`` lists, read only when it is shown; any value passes argparse.

    The command checks the value itself, with a "did you mean" (e.g. ``preset``); the
    names are the keys of ``module.attr``, imported only then, so that building the parser
    imports nothing heavy.
    """

    def __init__(self, module: str, attr: str) -> None:
        self._where = (module, attr)

    def __iter__(self) -> Iterator[str]:
        module, attr = self._where
        return iter(getattr(importlib.import_module(module), attr))

    def __contains__(self, value: object) -> bool:
        return True


class OneLineParser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line on stderr, exit code 2, and whose
    ``--help`` shows the defaults (:class:`DefaultsFormatter`)."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("formatter_class", DefaultsFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {one_line(message)} (see {self.prog} --help)\n")


def positive_int(text: str) -> int:
    """argparse type: an integer >= 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1, got {value}")
    return value


def positive_float(text: str) -> float:
    """argparse type: a number > 0 (``inf`` allowed: no limit)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}") from None
    if math.isnan(value) or value <= 0:
        raise argparse.ArgumentTypeError(f"must be a number > 0, got {text!r}")
    return value


def finite_positive_float(text: str) -> float:
    """argparse type: a finite number > 0."""
    value = positive_float(text)
    if math.isinf(value):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text!r}")
    return value


def integer_at_least(lo: int) -> Callable[[str], int]:
    """argparse type: an integer >= ``lo``."""

    def parse(text: str) -> int:
        try:
            n = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
        if n < lo:
            raise argparse.ArgumentTypeError(f"must be >= {lo}, got {n}")
        return n

    return parse


def _existing_ancestor(path: Path) -> Path:
    while not path.exists() and path != path.parent:
        path = path.parent
    return path


def _check_writable_folder(folder: Path, flag: str, shown: str) -> None:
    """UsageError unless files can be created in ``folder`` (or in the folder it would be in).

    The nearest existing folder is probed with a temporary file, removed at once: permission
    bits alone say yes to root on a read-only mount or in ``/proc``.
    """
    base = _existing_ancestor(folder)
    if not base.is_dir():
        raise UsageError(f"{flag} {shown}: {base} is a file, not a folder")
    try:
        fd, probe = tempfile.mkstemp(prefix=".finroll-probe-", dir=base)
    except OSError as exc:
        raise UsageError(f"{flag} {shown}: cannot write in {base} ({exc.strerror})") from None
    os.close(fd)
    os.unlink(probe)


def check_output_dir(path: str | Path, flag: str = "--out") -> Path:
    """The output folder ``path``, or UsageError if it is a file or cannot be written."""
    folder = Path(path)
    try:
        if folder.exists() and not folder.is_dir():
            raise UsageError(f"{flag} {path}: is a file, not a folder")
        _check_writable_folder(folder, flag, str(path))
    except UsageError:
        raise
    except (OSError, ValueError) as exc:  # a name too long, a NUL byte
        raise UsageError(f"{flag} {path!r}: not a usable path ({exc})") from None
    return folder


def check_output_file(path: str | Path, flag: str, stdout: bool = True) -> None:
    """UsageError unless ``path`` can be written as a file (``-``: stdout, if ``stdout``).

    A folder is refused; a device or FIFO (``/dev/null``, ``/dev/stdout``) is written
    straight, so only a regular or new file needs a writable folder.
    """
    if str(path) == "-":
        if not stdout:
            raise UsageError(f"{flag} -: give a file name (this output is not for stdout)")
        return
    target = Path(path)
    try:
        if target.is_dir():
            raise UsageError(f"{flag} {path}: is a folder, not a file")
        if target.exists() and not stat.S_ISREG(target.stat().st_mode):
            return
        _check_writable_folder(target.parent, flag, str(path))
    except UsageError:
        raise
    except (OSError, ValueError) as exc:
        raise UsageError(f"{flag} {path!r}: not a usable path ({exc})") from None


def weights_option(p: argparse.ArgumentParser) -> None:
    """Add ``--weights paper|bryson|PATH`` and ``--allow-code`` (:func:`finroll.tuned.run_options`
    reads them: a tuned.toml is data unless ``--allow-code`` is given)."""
    p.add_argument(
        "--weights",
        default=None,
        metavar="paper|bryson|PATH",
        help="weight set of every optimal controller, or a tuned.toml of options per "
        "controller (default: the scenario's, else each controller's)",
    )
    p.add_argument(
        "--allow-code",
        action="store_true",
        help='let --weights import the module of a [controllers."module:Class"] table '
        "(runs its code; only tables of the controllers run)",
    )


def controller_list(text: str) -> list[str]:
    """The names of a comma-separated ``--controllers`` value (at least one)."""
    names = [n.strip() for n in text.split(",") if n.strip()]
    if not names:
        raise argparse.ArgumentTypeError("give at least one controller name")
    return names


def variant_list(text: str) -> list[Any]:
    """argparse type: a ``--controllers`` value of variants (:mod:`finroll.variants`)."""
    from finroll.variants import parse_variants

    try:
        return parse_variants(text, "entry")
    except FinrollError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def add_variant_options(p: argparse.ArgumentParser, required: bool = False) -> None:
    """``--controllers`` as variants and the repeatable ``--set LABEL.OPTION=VALUE``."""
    p.add_argument(
        "--controllers",
        required=required,
        type=variant_list,
        default=None,
        metavar="ENTRIES",
        help="comma-separated controllers or variants [LABEL=]NAME[KEY=VALUE;...;"
        "estimator=NAME], e.g. lqr,kf=mpc-qp[estimator=kalman;wave_estimate=true] "
        "(docs/variants.md)",
    )
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="LABEL.OPTION=VALUE",
        help="set one option of the entry of that label (repeatable)",
    )


def checked_variants(variants: list[Any] | None, settings: list[str]) -> list[Any]:
    """``--controllers`` with ``--set`` applied, every name and value checked (UsageError)."""
    from finroll.variant_runs import check_variants
    from finroll.variants import apply_settings

    try:
        out = apply_settings(variants or [], settings)
        return check_variants(out)
    except FinrollError as exc:
        raise UsageError(str(exc)) from None


def estimator_name(text: str) -> str:
    """A registered estimator name (``--estimator``), else a usage error naming the known."""
    from finroll.estimation.registry import check_estimator_name

    try:
        return check_estimator_name(text)
    except FinrollError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def estimator_option(p: argparse.ArgumentParser) -> None:
    """``--estimator NAME``: the estimator between the sensors and the controllers."""
    p.add_argument(
        "--estimator",
        type=estimator_name,
        default=None,
        metavar="NAME",
        help="estimator the controllers are given (finroll estimators; default: the "
        "scenario's [estimator], ideal unless it says otherwise); the options of the "
        "scenario's [estimator] table that NAME takes are kept",
    )


def memory_option(p: argparse.ArgumentParser) -> None:
    """Add ``--max-memory-gb`` (the run size check of :mod:`finroll.simulation.run_size`)."""
    from finroll.simulation.run_size import DEFAULT_MEMORY_LIMIT_GB

    p.add_argument(
        "--max-memory-gb",
        type=positive_float,
        default=DEFAULT_MEMORY_LIMIT_GB,
        metavar="GB",
        help=f"refuse runs needing more memory (default {DEFAULT_MEMORY_LIMIT_GB:g}; inf: none)",
    )


def figures_option(p: argparse.ArgumentParser) -> None:
    """Add ``--figures png|svg|html``: the format of the report's figures."""
    p.add_argument(
        "--figures",
        choices=("png", "svg", "html"),
        default="png",
        help="format of the report's figures (embedded in report.html, beside report.md); "
        "html: report.html with interactive, zoomable figures, fully offline (needs plotly: "
        'pip install "finroll[interactive]")',
    )


def workers_option(p: argparse.ArgumentParser) -> None:
    """Add ``--workers N``: local processes (default: all CPUs; 0: in this process)."""
    p.add_argument(
        "--workers",
        type=integer_at_least(0),
        default=None,
        metavar="N",
        help="local processes (default: all; 0: in this process)",
    )


#: ``--plot`` file suffix -> matplotlib format.
PLOT_FORMATS = {".png": "png", ".svg": "svg", ".pdf": "pdf"}


def plot_format(path: str) -> str:
    """The figure format of a ``--plot`` file by its suffix (``x.svg`` is SVG, not PNG bytes).

    Raises
    ------
    UsageError
        For another suffix, naming the ones allowed.
    """
    suffix = Path(path).suffix.lower()
    if suffix not in PLOT_FORMATS:
        raise UsageError(
            f"--plot {path!r}: the suffix must be one of {', '.join(PLOT_FORMATS)} "
            "(the figure's format)"
        )
    return PLOT_FORMATS[suffix]
