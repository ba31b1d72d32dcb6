"""The one runner of "the passive reference, then each controller, metrics against it".

Every controller runs on the same resolved scenario (:meth:`Scenario.resolve`: one truth plant,
one sea, one problem shared by every controller), so on the same waves. The passive run is
always made first: it is the reference of the roll reduction, and it is reused as the run of
a requested ``passive`` without options. :func:`run_against_reference` is the runner; it is
called by :func:`run_comparison` (``finroll run``, ``finroll compare``, ``finroll reproduce``)
and by the sweep worker (:func:`finroll.sweep.worker.execute_task`, so ``finroll at-sea``).

A controller that cannot be built, or whose run does not go to its end (failed, capsized,
diverged), is reported in its :class:`ControllerRun` with its outcome, the time and the
reason, and NaN performance metrics; the other controllers' results are kept. A reference
that did not go to its end leaves every roll reduction NaN, with the reason in the notes.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from finroll.controllers.registry import make_controller
from finroll.errors import FinrollError
from finroll.scenario import ResolvedScenario, Scenario, resolve_scenario
from finroll.simulation.harness import SimResult, simulate
from finroll.simulation.numerical_warnings import NumericalWarnings
from finroll.simulation.outcome import OK
from finroll.simulation.run_size import DEFAULT_MEMORY_LIMIT_GB, check_run_size
from finroll.simulation.runs import ControllerRun, evaluated_run, run_options_of, unfinished_run
from finroll.variant_runs import controller_label, run_entries
from finroll.variants import Variant

if TYPE_CHECKING:
    from finroll.controllers.base import Controller, ControlProblem

__all__ = [
    "REFERENCE",
    "Comparison",
    "ControllerRun",
    "RunRequest",
    "controller_label",
    "run_against_reference",
    "run_comparison",
]

#: The reference of the 1-DOF plant (a scenario's own is ``ResolvedScenario.reference``).
REFERENCE = "passive"


@dataclass
class Comparison:
    """Every controller's run on one scenario, plus the passive reference.

    Attributes
    ----------
    resolved : ResolvedScenario
        What every run was built from (truth plant, sea, the controllers' problem).
    runs : dict of str to ControllerRun
        The requested runs by label, in the order requested.
    reference : SimResult
        The passive reference run.
    """

    resolved: ResolvedScenario
    runs: dict[str, ControllerRun]
    reference: SimResult
    _reference_run: ControllerRun | None = field(default=None, repr=False, compare=False)

    @property
    def scenario(self) -> Scenario:
        """The scenario the runs were made on."""
        return self.resolved.scenario

    @property
    def names(self) -> list[str]:
        """Requested controller names, in order."""
        return list(self.runs)

    @property
    def ok(self) -> bool:
        """True when every requested run went to its end (the reference may not have)."""
        return all(r.outcome == OK for r in self.runs.values())

    def all_runs(self) -> dict[str, ControllerRun]:
        """Every run by label, the reference first: what every output lists.

        The reference (:attr:`reference_name`: ``passive``, ``heading-pid`` on the container
        ship) is the requested run of that name when there is one, else its own run
        (metrics against itself: roll reduction 0). The Summary table, ``metrics.csv``,
        :meth:`to_dataframe`, the notebook view, :meth:`to_xarray` and the time series
        all list these runs, so they agree on what a run is.
        """
        name = self.reference_name
        ref = self.runs.get(name) or self.reference_run
        return {name: ref, **{n: r for n, r in self.runs.items() if n != name}}

    @property
    def reference_run(self) -> ControllerRun:
        """The reference as a run, labelled :attr:`reference_name`: its metrics against
        itself (made once)."""
        if self._reference_run is None:
            name = self.reference_name
            self._reference_run = evaluated_run(name, self.reference, self.reference)
        return self._reference_run

    def provenance(self) -> dict[str, Any]:
        """Where these runs came from (:func:`finroll.provenance.provenance`): version,
        command, the scenario's seeds and each run's resolved options, passive first."""
        from finroll.provenance import provenance

        runs = self.all_runs()
        return provenance(self.scenario, {n: r.options for n, r in runs.items()})

    def rows(self, plant: str | None = None) -> list[dict[str, Any]]:
        """One tidy row per run, passive first (:func:`.frames.comparison_rows`)."""
        from finroll.simulation.frames import comparison_rows

        return comparison_rows(self, plant)

    def to_dataframe(self, plant: str | None = None) -> Any:
        """The metrics as a tidy pandas DataFrame: a row per run (passive first), told apart by the
        ``plant``, ``scenario``, ``seed`` and ``controller`` columns (``pandas.concat`` of
        several comparisons stays tidy). Needs pandas (``pip install "finroll[data]"``)."""
        import pandas as pd

        return pd.DataFrame(self.rows(plant))

    def to_xarray(self) -> Any:
        """Every run's time series in one xarray Dataset over ``(controller, time)``, the
        passive reference first; a run that stopped early is NaN after its end. Needs
        xarray (``pip install "finroll[data]"``)."""
        import xarray as xr

        parts = [r.to_xarray().assign_coords(controller=[n]) for n, r in self.results().items()]
        return xr.concat(parts, "controller", join="outer")

    @property
    def reference_name(self) -> str:
        """The reference run's controller: ``passive`` (``heading-pid`` on the container
        ship, :attr:`ResolvedScenario.reference <finroll.scenario.ResolvedScenario.reference>`)."""
        return self.resolved.reference

    def results(self) -> dict[str, SimResult]:
        """Every run with a result by its label, the reference first (as
        :attr:`reference_name`, ``"passive"`` on the 1-DOF plant)."""
        out = {self.reference_name: self.reference}
        out.update({n: r.result for n, r in self.runs.items() if r.result is not None})
        return out

    def _repr_html_(self) -> str:
        from finroll.simulation.frames import comparison_html

        return comparison_html(self)

    def problems(self) -> list[str]:
        """One line per run that did not go to its end: ``"pid: capsized at t = ..."``.

        The passive reference has a line of its own when it stopped early and is not one of
        the requested runs: every roll reduction is then null.
        """
        out = [f"{name}: {run.error}" for name, run in self.runs.items() if run.outcome != OK]
        ref = self.reference_name
        if not self.reference.ok and ref not in self.runs:
            out.append(f"{ref} reference: {self.reference.error}; every roll reduction is null")
        return out


@dataclass(frozen=True)
class RunRequest:
    """One controller to run against the passive reference.

    Attributes
    ----------
    label : str
        The run's name in the result (unique within a call).
    build : callable
        ``build(problem) -> Controller``, given the scenario's shared ControlProblem.
    is_reference : bool
        True for a plain ``passive`` (no options): its run is the reference's, not made twice.
    estimator : str or None
        The registered estimator this run's controller is given (a variant's); None: the
        scenario's ``[estimator]``.
    """

    label: str
    build: Callable[[ControlProblem], Controller]
    is_reference: bool = False
    estimator: str | None = None


def _run_one(
    request: RunRequest,
    resolved: ResolvedScenario,
    reference: SimResult,
    *,
    strict: bool,
    progress: Callable[[int, int], Any] | None,
    memory_limit_gb: float,
) -> ControllerRun:
    """Build, run and evaluate one request against ``reference``.

    ``strict`` (a comparison): a FinrollError of the build (a bad option or value) is raised;
    any other exception of the build (a missing solver, even a SystemExit) is the run's error;
    the run needs no guard (the harness makes a controller's failure the run's outcome). Not
    strict (a sweep): every ``Exception`` of the build, the run or its evaluation is the run's
    error; a ``BaseException`` that is not one (KeyboardInterrupt, a SIGTERM's SystemExit)
    is passed on. RuntimeWarnings go to the run's error or notes, never to stderr.
    """
    seen = NumericalWarnings()
    try:
        with seen:
            controller = request.build(resolved.problem)
    except KeyboardInterrupt:
        raise
    except BaseException as exc:
        user_error = strict and isinstance(exc, FinrollError)  # a bad option or value
        not_a_failure = not strict and not isinstance(exc, Exception)  # a SIGTERM's exit
        if user_error or not_a_failure:
            raise
        error = f"{type(exc).__name__} in the build: {exc}" + seen.suffix()
        return unfinished_run(request.label, "not built", error, exc, reference)
    try:
        with seen:
            result = simulate(
                controller,
                resolved,
                estimator=request.estimator,
                progress=progress,
                memory_limit_gb=memory_limit_gb,
            )
            options = run_options_of(controller, result)
            run = evaluated_run(request.label, result, reference, options)
    except Exception as exc:
        if strict:
            raise
        error = f"{type(exc).__name__}: {exc}" + seen.suffix()
        return unfinished_run(request.label, "no result", error, exc, reference)
    seen.add_to(run.notes)
    return run


def run_against_reference(
    resolved: ResolvedScenario,
    requests: Sequence[RunRequest],
    *,
    strict: bool = True,
    progress: Callable[[str, int, int], Any] | None = None,
    on_start: Callable[[int | None], Any] | None = None,
    on_done: Callable[[Comparison, int], Any] | None = None,
    memory_limit_gb: float = math.inf,
) -> Comparison:
    """The passive reference, then each request, with metrics against the reference.

    Parameters
    ----------
    resolved : ResolvedScenario
        Every run is built from its problem and simulated on it.
    requests : sequence of RunRequest
        The runs, labels unique.
    strict : bool
        How failures are kept (see :func:`_run_one`): True for a comparison (a user's bad
        option is raised), False for a sweep (every ``Exception`` of a run is its error).
    progress : callable, optional
        ``progress(label, done_steps, total_steps)``; the reference is labelled by its name.
    on_start : callable, optional
        ``on_start(None)`` before the reference, ``on_start(i)`` before request ``i``.
    on_done : callable, optional
        ``on_done(comparison, i)`` as soon as request ``i`` has its :class:`ControllerRun`
        in ``comparison.runs`` (the comparison so far, with its ``reference``).
    memory_limit_gb : float [GB]
        Passed to each :func:`~finroll.simulation.harness.simulate` (the caller may have checked
        all).

    Raises
    ------
    Exception
        Whatever building or running the passive reference raised: without it there is
        nothing to compare with.
    """

    def tracker(label: str) -> Callable[[int, int], Any] | None:
        return None if progress is None else (lambda d, t: progress(label, d, t))

    if on_start is not None:
        on_start(None)
    ref = resolved.reference  # passive; the heading autopilot on the container ship
    passive = make_controller(ref, resolved.problem)
    reference = simulate(passive, resolved, progress=tracker(ref), memory_limit_gb=memory_limit_gb)
    comparison = Comparison(resolved, {}, reference)
    passive_options = run_options_of(passive, reference)
    comparison._reference_run = evaluated_run(ref, reference, reference, passive_options)
    for i, request in enumerate(requests):
        if on_start is not None:
            on_start(i)
        if request.is_reference:
            run = evaluated_run(request.label, reference, reference, passive_options)
        else:
            run = _run_one(
                request,
                resolved,
                reference,
                strict=strict,
                progress=tracker(request.label),
                memory_limit_gb=memory_limit_gb,
            )
        comparison.runs[request.label] = run
        if on_done is not None:
            on_done(comparison, i)
    return comparison


def run_comparison(
    scenario: ResolvedScenario | Scenario | str,
    controllers: str | type | Variant | Sequence[str | type | Variant],
    *,
    options: dict[str, dict[str, Any]] | None = None,
    progress: bool | Callable[[str, int, int], Any] | None = None,
    memory_limit_gb: float = DEFAULT_MEMORY_LIMIT_GB,
) -> Comparison:
    """Run ``controllers`` on ``scenario`` and compute their metrics.

    Parameters
    ----------
    scenario : ResolvedScenario, Scenario or str
        The scenario (resolved once here if it is not), or its name or path.
    controllers : str, class, Variant, or a sequence of them
        Registry names, ``"package.module:Class"`` entry points, controller classes taking
        ``(problem, **options)`` (a class runs under its ``name``, see
        :func:`controller_label`), or :class:`~finroll.variants.Variant` entries (their
        options and estimator, under their label); a controller given twice runs once.
    options : dict, optional
        Options per controller label, passed to ``make_controller`` (a variant's own options
        are laid over them); an optimal controller whose options set no ``weights`` takes
        the scenario's ``[controller] weights`` from its problem (``problem.default_weights``).
    progress : bool or callable, optional
        True: a ``tqdm.auto`` bar of simulated steps per run (a widget in Jupyter,
        :func:`finroll.progress.notebook_reporter`); a callable is called as
        ``progress(controller, done_steps, total_steps)``; None or False: no progress.
    memory_limit_gb : float [GB]
        Refuse a comparison whose runs would need more memory together
        (:func:`~finroll.simulation.run_size.check_run_size`).

    Raises
    ------
    FinrollError
        For an unknown controller name or option, two controllers of one label, or a
        comparison over the memory limit (before anything runs).
    """
    resolved = resolve_scenario(scenario)
    by_label = run_entries(controllers, options or {})
    ref = resolved.reference  # passive; the heading autopilot on the container ship
    plain = {n: c == ref and not o and e is None for n, (c, o, e) in by_label.items()}
    runs = len(by_label) + (ref not in by_label or not plain[ref])
    check_run_size(resolved.duration, resolved.Ts, runs, memory_limit_gb)
    chosen = {n: o for n, (_, o, _) in by_label.items()}
    from finroll.controllers.registry import check_run_options

    # a misspelt option fails here, before any run
    check_run_options(chosen, {n: c for n, (c, _, _) in by_label.items()})
    requests = [
        RunRequest(
            name,
            # mypy cannot type a lambda whose extra arguments have defaults
            lambda problem, _c=c, _n=name: make_controller(_c, problem, **chosen[_n]),  # type: ignore[misc]
            is_reference=plain[name],
            estimator=estimator,
        )
        for name, (c, _, estimator) in by_label.items()
    ]
    if progress is True:
        from finroll.progress import notebook_reporter

        progress = notebook_reporter()
    return run_against_reference(resolved, requests, progress=progress or None)
