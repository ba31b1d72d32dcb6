"""The Son & Nomoto (1982) container ship: a 4-DOF plant beside the 1-DOF fin-roll one.

Modules: :mod:`.data` (the published coefficients, with sources), :mod:`.params` (rudder
machinery, shaft, fins; the presets), :mod:`.forces` (hull, propeller and rudder forces),
:mod:`.model` (the one CasADi model), :mod:`.operating` (straight running),
:mod:`.linear` (MIMO linearisation, zeros, the prime form), :mod:`.lipschitz` (bound on the
nonlinear remainder), :mod:`.waves` (sway force, roll and yaw moment of the seas),
:mod:`.fins` (fin sizing), :mod:`.limit` (the right-half-plane zero and Poisson's integral),
:mod:`.manoeuvres` (turning circle and zig-zag). ``docs/son-nomoto.md`` describes them.
"""

from finroll.plant.son_nomoto.params import SHIP_PRESETS, SonNomotoParams, ship_preset

__all__ = ["SHIP_PRESETS", "SonNomotoParams", "ship_preset"]
