"""``rrd-nmpc-rti``: ``rrd-nmpc`` by real-time iteration, one SQP step per sample.

The NLP of ``rrd-nmpc`` (:mod:`.nmpc_nlp`: the same cost, model, limits and compiled
constraints), but each sample after the first takes one full SQP step from the previous
solution and its multipliers shifted (Diehl's real-time iteration with the Gauss-Newton
Hessian): the constraints are linearised there, with the initial-state row at the measured
state, and one QP is solved (CasADi's ``sqpmethod`` with ``max_iter = 1`` and no line search;
``qrqp``, an active-set method on the sparse QP). The first step after ``reset`` is solved to
convergence by IPOPT, the usual initialisation of the iteration, so the first command is
``rrd-nmpc``'s. A QP that fails falls back as ``rrd-nmpc`` does (the shifted previous plan).

The commands are not the converged NLP's: each is one Newton-type step from a start one
sample old, whose error is of the order of the change of the problem over a sample, squared
(``tests/ship/test_rrd_nmpc.py`` measures it against ``rrd-nmpc`` on its closed loop).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from finroll.controllers.base import Status
from finroll.controllers.mpc.nmpc import ipopt_status
from finroll.controllers.ship4.nmpc import RRDNonlinearMPC

__all__ = ["RRDRealTimeIterationMPC"]

#: ``sqpmethod``'s return status after its one step (the QP solved), or at convergence.
_STEPPED = {"Maximum_Iterations_Exceeded", "Solve_Succeeded"}


class RRDRealTimeIterationMPC(RRDNonlinearMPC):
    """``rrd-nmpc`` by real-time iteration (module docstring); the options of ``rrd-nmpc``,
    ``tol`` and ``max_iter`` those of the first (IPOPT) step."""

    name = "rrd-nmpc-rti"
    real_time_iteration = True

    def _solver_now(self) -> Any:
        """IPOPT for the first step after ``reset``, then one SQP step."""
        return self._solver if self._warm is None else self._rti

    def _status(self, solver: Any, return_status: str, violation: float, u0: float) -> Status:
        """OK when the SQP step was taken (its QP solved) with a finite first move; the
        first step's from IPOPT's status."""
        if solver is self._solver:
            return ipopt_status(return_status, violation, u0)
        return Status.OK if return_status in _STEPPED and np.isfinite(u0) else Status.FAILED
