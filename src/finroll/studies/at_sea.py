"""At sea: every controller in irregular seas, under plant uncertainty, and against fin size.

Three campaigns run on the sweep engine (:mod:`finroll.sweep`: local pool or Dask, resumable):

``at-sea``
    Irregular beam seas ``ss4``-``ss7`` (Bales 1983 mean Hs and most probable Tp), at least
    5 wave seeds each: RMS roll (mean and spread over seeds), roll reduction against passive
    on the same waves, fin usage, roll-induced motion sickness incidence at the deck edge
    (half the ship's beam off the centreline, :func:`finroll.simulation.metrics.deck_edge`, 2 h
    exposure) and the NORDFORSK (1987) merchant-ship criterion RMS roll <= 6 deg, judged on
    the mean over seeds.
``robustness``
    The truth plant with inertia, damping, GM and fin lift each changed by up to +-20 %
    (seeded uniform samples plus the nominal plant) while the controllers keep the nominal
    model, in ``ss6``: RMS roll per controller, worst case over the samples, and whether
    every run stayed bounded (no failure, max roll below :data:`BOUNDED_ROLL_DEG`).
``sizing``
    RMS roll in ``ss6`` against the fin area scaled 1x to 8x (model and truth alike), per
    controller: the smallest scale at which each formulation meets the criterion.

``plant="ship4"`` (``finroll at-sea --plant son-nomoto``) runs the same three studies on the
container ship (:mod:`finroll.studies.at_sea_ship`). The jobs are split: the campaigns
(:mod:`finroll.studies.at_sea_configs`, :mod:`finroll.studies.at_sea_ship`), the tables
(:mod:`finroll.studies.at_sea_tables`) and, here, running them (:func:`run_studies`); the
names of those modules are re-exported here.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from finroll.folders import check_folder, recover_folder
from finroll.studies.at_sea_configs import (
    FIN_SCALES,
    at_sea_config,
    robustness_config,
    sizing_configs,
    study_configs,
    with_estimator,
)
from finroll.studies.at_sea_ship import ship_study_configs
from finroll.studies.at_sea_tables import (
    BOUNDED_ROLL_DEG,
    COLUMNS,
    SHIP_COLUMNS,
    aggregate,
    needed_scale,
    paired_rows,
)
from finroll.sweep import read_results, run_campaign

if TYPE_CHECKING:
    from finroll.variants import Variant

__all__ = [
    "BOUNDED_ROLL_DEG",
    "COLUMNS",
    "ESTIMATED_VARIANTS",
    "FIN_SCALES",
    "PLANTS",
    "SHIP_ESTIMATED_VARIANTS",
    "aggregate",
    "at_sea_config",
    "campaign_folders",
    "configs_for",
    "needed_scale",
    "paired_rows",
    "robustness_config",
    "run_studies",
    "sizing_configs",
    "study_configs",
    "with_estimator",
]

#: ``--plant`` of ``finroll at-sea``: the name a user gives -> the plant family it runs on.
PLANTS = {"roll": "roll", "son-nomoto": "ship4"}

#: The estimated, wave-predicting variants every study runs by default beside the registered
#: (full-state) controllers: LQG (lqr with the LQ feed-forward of the estimated moment) and
#: the MPCs predicting with the Kalman filter's wave model (:mod:`finroll.variants`).
ESTIMATED_VARIANTS = (
    "lqg=lqr[estimator=kalman;wave_estimate=true]",
    "mpc-qp+kf=mpc-qp[estimator=kalman;wave_estimate=true]",
    "nmpc-rti+kf=nmpc-rti[estimator=kalman;wave_estimate=true]",
)
#: The container ship's: its MPCs predicting the three wave loads with the ship's Kalman
#: filter (:mod:`finroll.estimation.ship_filter`), rudder alone and fins + rudder.
SHIP_ESTIMATED_VARIANTS = (
    "rrd-mpc+kf=rrd-mpc[estimator=kalman;wave_estimate=true]",
    "rrd-fins-mpc+kf=rrd-fins-mpc[estimator=kalman;wave_estimate=true]",
)


def run_studies(
    out: str | Path,
    controllers: Sequence[str | Variant],
    *,
    seeds: int = 5,
    duration: float = 1800.0,
    samples: int = 12,
    scales: Iterable[float] = FIN_SCALES,
    studies: Sequence[str] | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    estimator: str | None = None,
    options: Mapping[str, Mapping[str, Any]] | None = None,
    run_cost: Mapping[str, float] | None = None,
    plant: str = "roll",
) -> dict[str, Any]:
    """Run (or resume) the studies into ``out/<study>`` and return their aggregated tables.

    ``run_cost`` (controller -> measured time per simulated second, as ``finroll at-sea``
    probes it) makes every run its own work unit, started longest first, so that the slow
    controllers' runs spread over the workers and none is left last alone. ``estimator``
    names the estimator of every run (None: the scenarios' own, ``ideal``). ``options`` gives
    controller name -> options for every study (``--weights``, :func:`finroll.tuned.run_options`).
    ``tables["settings"]`` holds the run length, transient and record [s], the seeds and
    samples, and the passive ship's linearised roll mode (``roll_wn_rad_s``, ``roll_zeta``)
    that sets how long a record its statistics need (:mod:`finroll.studies.record`).
    ``plant`` is the plant family (``"roll"``, or ``"ship4"``: the container ship's
    campaigns, its tables grouped by sea state and heading with :data:`SHIP_COLUMNS`, the
    settings saying ``plant`` and the reference ``heading-pid``).

    A report swap of ``out`` that a kill interrupted is repaired first (the study folders are
    where they belong), and a folder the report could not replace (the current folder, one
    with other files) is refused before any run.
    """
    from finroll.variant_runs import controller_label

    out, scales = Path(out), tuple(scales)
    recover_folder(out)
    todo = list(studies or ("at-sea", "robustness", "sizing"))
    study_folders = ["at-sea", "robustness", *(f"sizing-x{k:g}" for k in scales)]
    check_folder(out, keep=[*study_folders, *campaign_folders(out)])  # before hours of runs
    kw: dict[str, Any] = {"workers": workers, "scheduler": scheduler, "progress": progress}
    if run_cost:
        kw.update(run_cost=run_cost, task_runs=1)
    configs = configs_for(plant)(
        controllers,
        todo,
        seeds=seeds,
        duration=duration,
        samples=samples,
        scales=scales,
        options=options,
    )
    configs = {k: [with_estimator(c, estimator) for c in cs] for k, cs in configs.items()}
    first = next(iter(configs.values()))[0]
    wn, zeta = first.base.resolve().problem.linear_continuous.roll_mode()
    tables: dict[str, Any] = {
        "settings": {
            "duration_s": duration,
            "transient_s": first.base.transient,
            "record_s": duration - first.base.transient,
            "seeds": seeds,
            "sizing_seeds": min(seeds, 3),
            "samples": samples,
            "roll_wn_rad_s": wn,
            "roll_zeta": zeta,
        }
    }
    ship = plant == "ship4"
    columns = SHIP_COLUMNS if ship else COLUMNS
    if ship:
        from finroll.scenario.ship import REFERENCE

        tables["settings"].update(plant=plant, reference=REFERENCE)
    if "at-sea" in configs:
        (cfg,) = configs["at-sea"]
        run_campaign(cfg, out / "at-sea", **kw)
        rows = read_results(out / "at-sea", cfg)
        sea = ("sea_state", "heading_deg") if ship else ("sea_state",)
        tables["at-sea"] = aggregate(rows, (*sea[:1], "Hs_m", *sea[1:], "controller"), columns)
        ref = controller_label(controllers[0]) if controllers else None
        tables["at-sea-paired"] = paired_rows(rows, sea, ref)
    if "robustness" in configs:
        (cfg,) = configs["robustness"]
        run_campaign(cfg, out / "robustness", **kw)
        rows = read_results(out / "robustness", cfg)
        tables["robustness"] = aggregate(rows, ("controller",), columns)
        tables["robustness-samples"] = rows
    if "sizing" in configs:
        sizing = []
        for k, cfg in zip(scales, configs["sizing"], strict=True):
            run_campaign(cfg, out / f"sizing-x{k:g}", **kw)
            rows = read_results(out / f"sizing-x{k:g}", cfg)
            for entry in aggregate(rows, ("controller",), columns):
                sizing.append({"fin_scale": k, **entry})
        tables["sizing"] = sizing
    return tables


def configs_for(plant: str) -> Any:
    """The function making the campaigns of plant family ``plant``: :func:`study_configs`
    (``"roll"``) or :func:`~finroll.studies.at_sea_ship.ship_study_configs` (``"ship4"``)."""
    return ship_study_configs if plant == "ship4" else study_configs


def campaign_folders(out: Path) -> list[str]:
    """Names of the campaign folders (a ``runs`` store inside) in ``out``."""
    return [e.name for e in out.iterdir() if (e / "runs").is_dir()] if out.is_dir() else []
