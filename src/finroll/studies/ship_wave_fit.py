"""The container ship's wave model, fitted: ``python -m finroll.studies.ship_wave_fit SCENARIO``.

Prints, as JSON, the wave model the ship's ``kalman`` designs for the scenario's sea
(:func:`~finroll.estimation.ship_waves.design_ship_wave_model`: its sections, its fit per
load) and the fraction of the sea's roll-moment variance above 0.3, 0.44, 0.6 and 1 rad/s
(:func:`~finroll.estimation.ship_waves.ship_load_spectra`). A scenario of the 1-DOF plant
or an unknown name is a usage error (exit 2).
"""

from __future__ import annotations

from finroll.estimation.ship_waves import design_ship_wave_model, ship_load_spectra

__all__ = ["main"]


def main(argv: list[str] | None = None) -> int:
    """``python -m finroll.studies.ship_wave_fit SCENARIO [--wave-model auto] [--order 4]``:
    the wave model's fit per load (its ``info``) and the fraction of the roll moment's
    variance above 0.3, 0.44, 0.6 and 1 rad/s, as JSON."""
    import argparse

    from finroll.errors import FinrollError
    from finroll.io import dumps_strict
    from finroll.scenario import load_scenario

    p = argparse.ArgumentParser(prog="python -m finroll.studies.ship_wave_fit")
    p.add_argument("scenario")
    p.add_argument("--wave-model", default="auto", choices=("auto", "spectrum", "resonator"))
    p.add_argument("--order", type=int, default=4, choices=(2, 4, 6))
    a = p.parse_args(argv)
    try:
        rs = load_scenario(a.scenario).resolve()
        if rs.family != "ship4":
            raise FinrollError(f"{a.scenario}: not a container-ship scenario")
        model, _ = design_ship_wave_model(a.wave_model, rs.sea, rs.params, order=a.order)  # type: ignore[arg-type]
    except FinrollError as exc:
        p.error(str(exc).splitlines()[0])
    spectra = ship_load_spectra(rs.sea, rs.params)  # type: ignore[arg-type]
    S = spectra.S[1]
    above = {f"{c:g}": float(S[spectra.we > c].sum() / S.sum()) for c in (0.3, 0.44, 0.6, 1.0)}
    out = {"name": model.name, "nw": model.nw, **model.info}
    print(dumps_strict({**out, "K_w_variance_fraction_above_rad_s": above}, indent=2))
    return 0


if __name__ == "__main__":
    import sys

    sys.exit(main())
