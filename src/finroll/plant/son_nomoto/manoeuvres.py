"""Standard manoeuvres of the container ship in calm water: turning circle and zig-zag.

Both run the truth step of :class:`.model.SonNomotoModel` (the rudder's limits applied
exactly) from straight running at a shaft speed, with the command held over samples of
``Ts`` = 0.05 s; the zig-zag reverses the rudder inside the sample where the heading passes
the switching heading (at the time interpolated linearly between the samples).

Turning circle (rudder ``delta`` from t = 0, the shaft command held): *advance* and
*transfer* are the distance along and across the approach course travelled when the heading
has changed by 90 deg, the *tactical diameter* the transfer at 180 deg (positions of the
centre of gravity, interpolated linearly in heading between samples); the *steady* turn is
read after one and a half turns (540 deg; at 10 deg rudder and 70 rpm the yaw rate then
changes by less than 1e-5 of itself per half turn): its diameter ``2 U / |r|``, heel, speed
and speed loss against the approach speed. A positive rudder angle turns to starboard.

Zig-zag ``delta / psi_s`` (IMO's 10/10 and 20/20): rudder to ``+delta``; each time the
heading passes ``+psi_s`` (``-psi_s``) the rudder is reversed. The first and second
overshoot are how far the heading goes past ``psi_s`` after the first and the second
reversal; the period is the time from the first to the third reversal (a full cycle).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from finroll import validate
from finroll.errors import FinrollError, ParameterError
from finroll.plant.son_nomoto.model import SonNomotoModel
from finroll.plant.son_nomoto.operating import RPM_RANGE, straight_running
from finroll.plant.son_nomoto.params import SonNomotoParams
from finroll.units import from_deg, to_deg
from finroll.validate import Interval

__all__ = ["Track", "TurningCircle", "ZigZag", "simulate", "turning_circle", "zigzag"]

#: Command sample of the manoeuvres [s] and RK4 substeps in it.
MANOEUVRE_TS, MANOEUVRE_SUBSTEPS = 0.05, 2


@dataclass(frozen=True)
class Track:
    """A simulated manoeuvre: times [s], states (rows, the model's order), rudder command
    [rad] at the end of each sample, the times of the rudder reversals [s]."""

    t: np.ndarray
    x: np.ndarray
    delta_c: np.ndarray
    names: tuple[str, ...]
    switch_times: tuple[float, ...] = ()

    def __getitem__(self, name: str) -> np.ndarray:
        return self.x[:, self.names.index(name)]

    @property
    def speed(self) -> np.ndarray:
        """``U = sqrt(u^2 + v^2)`` [m/s]."""
        return np.hypot(self["u"], self["v"])


def simulate(
    model: SonNomotoModel,
    x0: np.ndarray,
    u0: np.ndarray,
    duration: float,
    stop: Callable[[np.ndarray, int], bool] | None = None,
    reverse: Callable[[np.ndarray, float], float] | None = None,
) -> Track:
    """Run the truth step from ``x0`` with the commands ``u0`` held.

    ``reverse(x, delta_c)``, when given, reverses the rudder command where it changes sign
    from negative to non-negative: at the time inside the sample where it crosses zero
    (linear between the samples), the sample then integrated in two parts. Stops at
    ``duration`` [s], when ``stop(x, reversals so far)`` is true, or with an error if the
    state stops being finite.
    """
    step = model.truth_step(MANOEUVRE_TS, MANOEUVRE_SUBSTEPS)
    tau = np.zeros((3, 2 * MANOEUVRE_SUBSTEPS + 1))
    n = math.ceil(duration / MANOEUVRE_TS)
    xs, cmds = np.empty((n + 1, model.nx)), np.empty(n + 1)
    x, u = np.array(x0, dtype=float), np.array(u0, dtype=float)
    xs[0], cmds[0], k = x, u[0], 0
    switches: list[float] = []
    for k in range(n):
        x_next = np.asarray(step(x, u, tau)[0]).ravel()
        if reverse is not None and (g1 := reverse(x_next, u[0])) >= 0.0:
            g0 = reverse(x, u[0])
            part = MANOEUVRE_TS * min(max(g0 / (g0 - g1), 1e-6), 1.0 - 1e-6)
            x_mid = _partial_step(model, part, x, u)
            u[0] = -u[0]
            x_next = _partial_step(model, MANOEUVRE_TS - part, x_mid, u)
            switches.append(k * MANOEUVRE_TS + part)
        x = x_next
        if not np.all(np.isfinite(x)):
            t_bad = (k + 1) * MANOEUVRE_TS
            raise FinrollError(f"manoeuvre: the state stopped being finite at t = {t_bad:g} s")
        xs[k + 1], cmds[k + 1] = x, u[0]
        if stop is not None and stop(x, len(switches)):
            break
    t = np.arange(k + 2) * MANOEUVRE_TS
    return Track(t, xs[: k + 2], cmds[: k + 2], model.state_names, tuple(switches))


def _partial_step(model: SonNomotoModel, dt: float, x: np.ndarray, u: np.ndarray) -> np.ndarray:
    """One truth step of ``dt`` seconds (one RK4 step, ``dt`` <= the manoeuvre sample)."""
    tau = np.zeros((3, 3))
    return np.asarray(model.truth_step(dt, 1)(x, u, tau)[0]).ravel()


def _at_heading(track: Track, target: float, quantity: np.ndarray) -> float | None:
    """``quantity`` where ``|psi|`` first reaches ``target`` [rad], linear in heading."""
    psi = np.abs(track["psi"])
    after = np.nonzero(psi >= target)[0]
    if after.size == 0 or after[0] == 0:
        return None
    i = after[0]
    f = (target - psi[i - 1]) / (psi[i] - psi[i - 1])
    return float(quantity[i - 1] + f * (quantity[i] - quantity[i - 1]))


def _check(params: SonNomotoParams, rudder: float, rpm: float) -> tuple[float, float]:
    limit = params.rudder_max
    delta = validate.real("rudder_deg", rudder, Interval(0.0, lo_open=True), "deg")
    if from_deg(delta) > limit * (1 + 1e-12):
        raise ParameterError(
            "rudder_deg", rudder, f"<= {to_deg(limit):g} (the rudder limit of {params.name})", "deg"
        )
    return from_deg(delta), validate.real("rpm", rpm, RPM_RANGE, "rpm")


@dataclass(frozen=True)
class TurningCircle:
    """Measures of a turning circle (SI; ``None`` when the turn did not get there).

    ``steady_heel`` is signed (``phi``, starboard down positive); ``largest_inward_heel`` is
    the magnitude of the early heel into the turn [rad].
    """

    rudder: float
    rpm: float
    approach_speed: float
    advance: float | None
    transfer: float | None
    tactical_diameter: float | None
    steady_diameter: float | None
    steady_heel: float | None
    steady_speed: float | None
    steady_yaw_rate: float | None
    largest_inward_heel: float
    length: float
    track: Track

    @property
    def complete(self) -> bool:
        """True when every measure exists (the ship turned through 540 deg)."""
        return None not in (self.advance, self.tactical_diameter, self.steady_diameter)

    def to_dict(self) -> dict[str, Any]:
        """Measures with units in the names (m, deg, %, and lengths ``L``)."""
        L = self.length

        def lengths(v: float | None) -> float | None:
            return None if v is None else v / L

        speed_loss = (
            None
            if self.steady_speed is None
            else 100.0 * (1.0 - self.steady_speed / self.approach_speed)
        )
        heel = None if self.steady_heel is None else to_deg(self.steady_heel)
        outward = None
        if self.steady_heel is not None and self.steady_yaw_rate is not None:
            outward = bool(self.steady_heel * self.steady_yaw_rate < 0.0)
        return {
            "kind": "turning-circle",
            "rudder_deg": to_deg(self.rudder),
            "rpm": self.rpm,
            "approach_speed_m_s": self.approach_speed,
            "advance_m": self.advance,
            "transfer_m": self.transfer,
            "tactical_diameter_m": self.tactical_diameter,
            "steady_diameter_m": self.steady_diameter,
            "advance_L": lengths(self.advance),
            "tactical_diameter_L": lengths(self.tactical_diameter),
            "steady_diameter_L": lengths(self.steady_diameter),
            "steady_heel_deg": heel,
            "steady_heel_outward": outward,
            "largest_inward_heel_deg": to_deg(self.largest_inward_heel),
            "steady_speed_m_s": self.steady_speed,
            "speed_loss_pct": speed_loss,
            "steady_yaw_rate_deg_s": None
            if self.steady_yaw_rate is None
            else to_deg(self.steady_yaw_rate),
            "complete": self.complete,
        }


def turning_circle(
    params: SonNomotoParams, rudder_deg: float = 10.0, rpm: float = 70.0, max_time: float = 4000.0
) -> TurningCircle:
    """The turning circle at ``rudder_deg`` [deg] from straight running at ``rpm``."""
    delta, rpm = _check(params, rudder_deg, rpm)
    model = SonNomotoModel(params)
    x0, u0 = straight_running(params, rpm)
    end = 3.0 * math.pi
    u0[0] = delta
    track = simulate(model, x0, u0, max_time, stop=lambda x, _: abs(x[5]) >= end)
    done = abs(track["psi"][-1]) >= end
    phi, r = track["phi"], track["r"]
    sign = math.copysign(1.0, delta)
    inward = phi * sign  # a starboard turn (r > 0) heels inward to starboard (phi > 0)
    U_end, r_end = float(track.speed[-1]), float(r[-1])
    return TurningCircle(
        rudder=delta,
        rpm=rpm,
        approach_speed=float(x0[0]),
        advance=_at_heading(track, math.pi / 2, track["x"]),
        transfer=_opt_abs(_at_heading(track, math.pi / 2, track["y"])),
        tactical_diameter=_opt_abs(_at_heading(track, math.pi, track["y"])),
        steady_diameter=2.0 * U_end / abs(r_end) if done else None,
        steady_heel=float(phi[-1]) if done else None,
        steady_speed=U_end if done else None,
        steady_yaw_rate=r_end if done else None,
        largest_inward_heel=max(0.0, float(np.max(inward))),
        length=params.data.L,
        track=track,
    )


def _opt_abs(v: float | None) -> float | None:
    return None if v is None else abs(v)


@dataclass(frozen=True)
class ZigZag:
    """Measures of a zig-zag (SI; ``None`` when it did not get there)."""

    rudder: float
    switch_heading: float
    rpm: float
    first_overshoot: float | None
    second_overshoot: float | None
    period: float | None
    time_to_first_switch: float | None
    switch_times: tuple[float, ...]
    track: Track

    @property
    def complete(self) -> bool:
        """True when both overshoots and the period exist."""
        return None not in (self.first_overshoot, self.second_overshoot, self.period)

    def to_dict(self) -> dict[str, Any]:
        """Measures with units in the names (deg, s)."""

        def deg(v: float | None) -> float | None:
            return None if v is None else to_deg(v)

        return {
            "kind": "zigzag",
            "rudder_deg": to_deg(self.rudder),
            "switch_heading_deg": to_deg(self.switch_heading),
            "rpm": self.rpm,
            "first_overshoot_deg": deg(self.first_overshoot),
            "second_overshoot_deg": deg(self.second_overshoot),
            "period_s": self.period,
            "time_to_first_switch_s": self.time_to_first_switch,
            "switch_times_s": list(self.switch_times),
            "complete": self.complete,
        }


def zigzag(
    params: SonNomotoParams,
    rudder_deg: float = 10.0,
    switch_deg: float | None = None,
    rpm: float = 70.0,
    reversals: int = 4,
    max_time: float = 3000.0,
) -> ZigZag:
    """The ``rudder_deg / switch_deg`` zig-zag (``switch_deg`` defaults to ``rudder_deg``)."""
    delta, rpm = _check(params, rudder_deg, rpm)
    switch = from_deg(
        validate.real(
            "switch_deg",
            rudder_deg if switch_deg is None else switch_deg,
            Interval(0.0, 90.0, lo_open=True),
            "deg",
        )
    )
    model = SonNomotoModel(params)
    x0, u0 = straight_running(params, rpm)
    u0[0] = delta
    psi_i = model.index("psi")
    track = simulate(
        model,
        x0,
        u0,
        max_time,
        stop=lambda x, done: done > reversals,
        reverse=lambda x, cmd: math.copysign(1.0, cmd) * x[psi_i] - switch,
    )
    psi, t, switches = track["psi"], track.t, track.switch_times

    def overshoot(k: int) -> float | None:
        if len(switches) <= k:
            return None
        window = (t >= switches[k]) & (t <= (switches[k + 1] if len(switches) > k + 1 else t[-1]))
        return float(np.max(np.abs(psi[window])) - switch)

    return ZigZag(
        rudder=delta,
        switch_heading=switch,
        rpm=rpm,
        first_overshoot=overshoot(0) if len(switches) > 1 else None,
        second_overshoot=overshoot(1) if len(switches) > 2 else None,
        period=switches[2] - switches[0] if len(switches) > 2 else None,
        time_to_first_switch=switches[0] if switches else None,
        switch_times=tuple(switches),
        track=track,
    )
