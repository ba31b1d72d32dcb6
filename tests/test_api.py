"""The public API: every lazy export resolves, and importing finroll pulls in no solver."""

from __future__ import annotations

import subprocess
import sys

import finroll


def test_every_export_resolves():
    for name in finroll.__all__:
        assert getattr(finroll, name) is not None


def test_import_is_light():
    code = "import sys, finroll; print(any(m in sys.modules for m in ('casadi', 'cvxpy', 'osqp')))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
