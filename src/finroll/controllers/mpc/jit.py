"""Compiling a CasADi function to machine code, once per problem (``nmpc-rti``'s ``jit``).

CasADi's virtual machine evaluates an SX function at about 1.7 ns per instruction; the
compiled code is several times faster where a C compiler is on ``PATH``, and rounds the same
way (no floating-point contraction), so a closed loop does not depend on whether it was
compiled.

The function's C code (CasADi's code generation, deterministic for the same expression) is
hashed with the compiler, its flags and CasADi's version; the shared library is kept under
that hash in the user cache folder (:mod:`finroll.cache`), so a sweep, a test session or the
next run compiles each problem once, and a changed ship, sample time or tool compiles anew.
Concurrent processes that miss the cache at once each compile into a private temporary name
and move the library into place atomically: the last one wins with identical bytes.
"""

from __future__ import annotations

import contextlib
import functools
import os
import shutil
import subprocess
import sys
import tempfile
import warnings
from collections.abc import Sequence
from pathlib import Path

import casadi as ca
import numpy as np

from finroll.cache import content_key, private_folder

__all__ = [
    "COMPILE_TIMEOUT_S",
    "JIT_COMPILERS",
    "JIT_FLAGS",
    "cache_key",
    "find_compiler",
    "jit_compile",
]

#: C compilers tried, in order.
JIT_COMPILERS = ("gcc", "cc", "clang")
#: Flags of the compilation: no floating-point contraction (no fused multiply-add), so the
#: compiled code rounds as CasADi's virtual machine does.
JIT_FLAGS = ("-O2", "-ffp-contract=off", "-fPIC", "-shared")
#: A compilation taking longer than this [s] is abandoned (the virtual machine is used).
COMPILE_TIMEOUT_S = 300.0

_SUFFIX = {"darwin": ".dylib", "win32": ".dll"}.get(sys.platform, ".so")


def find_compiler() -> str | None:
    """Path of the first of :data:`JIT_COMPILERS` on ``PATH`` (None: no compiler)."""
    return next((p for p in map(shutil.which, JIT_COMPILERS) if p), None)


@functools.lru_cache(maxsize=8)
def _compiler_identity(compiler: str) -> str:
    """The compiler's ``--version`` text (part of the cache key)."""
    try:
        done = subprocess.run(
            [compiler, "--version"], capture_output=True, text=True, timeout=30, check=False
        )
    except (OSError, subprocess.SubprocessError):
        return compiler
    return f"{compiler}\n{done.stdout}"


def cache_key(source: str, compiler: str) -> str:
    """The cache entry of a C source: its hash with the compiler, the flags and CasADi's
    version (32 hex digits)."""
    parts = [source, _compiler_identity(compiler), *JIT_FLAGS, ca.CasadiMeta.version()]
    return content_key(parts)[:32]


def _source(fn: ca.Function, companions: Sequence[ca.Function] = ()) -> str:
    """The C code CasADi generates for ``fn`` and ``companions`` (no main, no mex)."""
    with tempfile.TemporaryDirectory(prefix="finroll-codegen-") as tmp:
        gen = ca.CodeGenerator(f"{fn.name()}.c", {"with_header": False})
        for f in (fn, *companions):
            gen.add(f)
        gen.generate(os.path.join(tmp, ""))
        return Path(tmp, f"{fn.name()}.c").read_text(encoding="utf-8")


def _build(source: str, library: Path, compiler: str) -> None:
    """Compile ``source`` into ``library`` through a private temporary name (atomic)."""
    fd, tmp_c = tempfile.mkstemp(suffix=".c", dir=library.parent)
    tmp_lib = tmp_c[:-2] + _SUFFIX
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(source)
        done = subprocess.run(
            [compiler, *JIT_FLAGS, tmp_c, "-o", tmp_lib, "-lm"],
            capture_output=True,
            text=True,
            timeout=COMPILE_TIMEOUT_S,
            check=False,
        )
        if done.returncode != 0:
            last = (done.stderr.strip().splitlines() or [f"exit code {done.returncode}"])[-1]
            raise RuntimeError(last)
        os.replace(tmp_lib, library)
    finally:
        for path in (tmp_c, tmp_lib):
            with contextlib.suppress(OSError):
                os.unlink(path)


def jit_compile(
    fn: ca.Function,
    *,
    purpose: str = "nmpc-rti",
    probe: list[np.ndarray] | None = None,
    companions: Sequence[ca.Function] = (),
) -> tuple[ca.Function, str | None]:
    """``fn`` compiled to machine code (from the cache when compiled before), if possible.

    Parameters
    ----------
    fn : casadi.Function
        An ``SXFunction`` (any function CasADi can generate C code for).
    purpose : str
        Who asks (named in the warning when compiling is not possible).
    probe : list of ndarray, optional
        The inputs the compiled function is checked at (default: ``linspace(0.1, 0.9)`` over
        each input's nonzeros; give a point where ``fn`` is finite when that one is not, e.g.
        a ship model at zero shaft speed).
    companions : sequence of casadi.Function
        Further functions compiled into the same library; one named ``jac_`` + ``fn``'s name
        (inputs ``fn``'s inputs and outputs, outputs the Jacobian blocks) is the compiled
        function's derivative for CasADi.

    Returns
    -------
    function : casadi.Function
        The compiled function (``casadi.external`` of the cached library), or ``fn`` itself.
    compiler : str or None
        Path of the C compiler; None when ``fn`` is returned (a ``RuntimeWarning`` says why).

    Notes
    -----
    The compiled function is checked against ``fn`` at one point (``probe``) before it is used;
    a library that does not reproduce it there, or where ``fn`` is not finite, is not used (and
    is removed from the cache).
    """
    compiler = find_compiler()
    if compiler is None:
        names = ", ".join(JIT_COMPILERS)
        return _no_jit(fn, purpose, f"no C compiler on PATH (tried {names})")
    try:
        source = _source(fn, companions)
        folder = private_folder("casadi", cache_key(source, compiler))
        library = folder / f"{fn.name()}{_SUFFIX}"
        if not library.exists():
            _build(source, library, compiler)
        compiled = ca.external(fn.name(), str(library))
        if probe is None:
            probe = [np.linspace(0.1, 0.9, fn.nnz_in(i)) for i in range(fn.n_in())]
        got = [np.asarray(r, dtype=float) for r in compiled.call(probe)]
    except (OSError, RuntimeError, subprocess.SubprocessError) as err:
        text = str(err).strip()
        last = text.splitlines()[-1] if text else type(err).__name__
        return _no_jit(fn, purpose, f"compiling with {compiler} failed ({last.split(': ', 1)[-1]})")
    want = [np.asarray(r, dtype=float) for r in fn.call(probe)]
    if not all(np.allclose(g, w, rtol=1e-12, atol=0.0) for g, w in zip(got, want, strict=True)):
        with contextlib.suppress(OSError):
            library.unlink()
        return _no_jit(fn, purpose, f"the code compiled by {compiler} does not reproduce it")
    return compiled, compiler


def _no_jit(fn: ca.Function, purpose: str, reason: str) -> tuple[ca.Function, None]:
    warnings.warn(
        f"{purpose}: not compiled: {reason}; using CasADi's virtual machine (same numbers, slower)",
        RuntimeWarning,
        stacklevel=3,
    )
    return fn, None
