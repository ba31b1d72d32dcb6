"""``phase-lead``: the classical stabiliser law, full fin against the roll rate advanced by a lead.

Sampled at Ts (state at ``t_k``, command held over the sample)::

    s_k = p_k cos(theta) - omega phi_k sin(theta)        roll rate advanced by theta at omega
    v_k = -u_max tanh(s_k / (omega roll_sat))            smooth sign (roll_sat -> 0: a relay)
    u_k = v_k limited to |u| <= u_max, |u_k - u_(k-1)| <= slew Ts

The advance is exact for a sinusoid at ``omega``: for ``phi = a cos(omega t)``,
``p(t + theta/omega) = p cos(theta) - omega phi sin(theta)``. No filter state, two measured
states, no extra noise gain.

Lead ``theta`` (``lead_deg``): ``"auto"`` is the delay from the command to the fundamental of
a rate-limited relay's fin moment at ``omega``: the zero-order hold ``Ts/2``, the switch seen
up to a sample late ``Ts/2``, the slew ramp ``u_max/slew`` (the trapezoid's fundamental is
centred half-way through the ``2 u_max/slew`` reversal) and the actuator lag
``atan(omega T_e)``::

    theta = omega (Ts + u_max/slew) + atan(omega T_e)

40.8 deg at ``omega_n = 0.419 rad/s`` (Ts 0.5 s, 20 deg at 20 deg/s, T_e 0.2 s). On the
paper's resonant sea the relay reaches 93.8 % (printed) / 89.4 % (consistent) of the
fin-authority bound ``(4/pi) M_fin/tau0``, with a plateau for leads of 35-45 deg (0 deg:
80 / 75 %). ``"linear"`` keeps only the delay of a linear law, ``omega Ts/2 + atan(omega
T_e)`` (10.8 deg, the one a rate-weighted LQR finds).

Caution: a positive lead is a *positive* roll-angle feedback. Small-signal the law is
``u = -k_p p - k_phi phi`` with ``k_p = (u_max/width) cos(theta)`` and
``k_phi = -(u_max/width) omega sin(theta)``; it lowers the effective GM by
``K_alpha |k_phi| / (Delta GM)`` (:attr:`PhaseLead.gm_change`). The relay bounds this by the
fin authority (its static heel), a linear (large ``roll_sat``) law does not; with big fins a
near-relay with a 40 deg lead can self-excite a roll. In irregular seas above the roll
resonance this softening is part of why the law reduces roll.

Options: ``omega`` (``"auto"``, the default: the sea's peak encounter frequency on an
irregular sea, the natural roll frequency on a regular wave, in calm water and without a
scenario; ``"natural"``: the model's natural roll frequency; ``"sea"``: the peak encounter
frequency of the scenario's sea, ``problem.sea_frequency``, falling back to the natural one
when the problem has none; or a number [rad/s]); ``lead_deg``; ``roll_sat_deg``,
the switching smoothness and the effort knob (default 0.05 deg: a relay for any roll above
about 0.2 deg; 1 deg: 93 / 89 %, 10 deg: 67 / 72 % of the bound); ``u_max``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from finroll import validate
from finroll.controllers import options as opt
from finroll.controllers.base import ControllerBase, ControlProblem, Status, StepResult
from finroll.controllers.baselines.common import limit_command, resolve_u_max, u_max_option
from finroll.controllers.options import Options, options_class
from finroll.errors import ParameterError
from finroll.units import from_deg
from finroll.validate import POSITIVE, Interval

__all__ = ["DEFAULT_ROLL_SAT_DEG", "PhaseLead", "PhaseLeadOptions", "lead_angle"]

#: Default switching smoothness [deg]: the law is a relay for rolls above about 0.2 deg.
DEFAULT_ROLL_SAT_DEG = 0.05
_LEADS = ("auto", "linear")
_OMEGAS = ("auto", "natural", "sea")


def lead_angle(problem: ControlProblem, omega: float, u_max: float, kind: str = "auto") -> float:
    """The delay-compensating lead [rad] at ``omega`` [rad/s] (see the module docstring).

    ``"auto"``: ``omega (Ts + u_max/slew) + atan(omega T_e)``; ``"linear"``:
    ``omega Ts/2 + atan(omega T_e)``.
    """
    prm, Ts = problem.params, problem.Ts
    delay = Ts / 2.0 + (Ts / 2.0 + u_max / prm.slew if kind == "auto" else 0.0)
    return omega * delay + math.atan(omega * prm.T_e)


def _text_or_number(name: str, value: Any, words: tuple[str, ...], within: Interval) -> Any:
    if isinstance(value, str):
        if value in words:
            return value
    elif not isinstance(value, bool):
        try:
            return validate.real(name, value, within)
        except ParameterError:
            pass
    allowed = " or ".join(repr(w) for w in words) + f" or a number {within.describe()}"
    raise ParameterError(name, value, allowed)


def _lead(name: str, value: Any) -> Any:
    return _text_or_number(name, value, _LEADS, Interval(-90.0, 90.0, lo_open=True, hi_open=True))


def _omega(name: str, value: Any) -> Any:
    return _text_or_number(name, value, _OMEGAS, POSITIVE)


@options_class
class PhaseLeadOptions(Options):
    """Options of ``phase-lead``."""

    omega: Any = opt.option(
        "auto",
        "Frequency of the advance: 'auto' is 'sea' on an irregular sea and 'natural' "
        "otherwise; 'natural' the roll frequency of the model, 'sea' the peak encounter "
        "frequency of the scenario's sea (natural without one), or a number.",
        unit="rad/s",
        allowed="'auto', 'natural', 'sea' or a number > 0",
        check=_omega,
    )
    lead_deg: Any = opt.option(
        "auto",
        "Lead angle: 'auto' compensates the relay's delay (ZOH, late switch, slew, actuator), "
        "'linear' a linear law's (ZOH, actuator), or a number.",
        unit="deg",
        allowed="'auto', 'linear' or a number in (-90, 90)",
        check=_lead,
    )
    roll_sat_deg: float = opt.real(
        DEFAULT_ROLL_SAT_DEG,
        "Switching smoothness: the tanh width is omega roll_sat (small: a relay); the effort knob.",
        unit="deg",
        within=POSITIVE,
    )
    u_max: float | None = u_max_option()


class PhaseLead(ControllerBase):
    """Full fin against the roll rate advanced by a lead angle, smooth-switched, rate limited.

    Parameters
    ----------
    problem : ControlProblem
    **options
        :class:`PhaseLeadOptions` (``finroll controllers phase-lead`` lists them).

    Attributes
    ----------
    omega, lead, width, u_max : float
        Frequency of the advance [rad/s], lead [rad], tanh width ``omega roll_sat`` [rad/s],
        command limit [rad].
    k_p, k_phi : float
        Small-signal gains ``u = -k_p p - k_phi phi`` [rad/(rad/s), rad/rad].
    gm_change : float
        Relative change of the effective ``Delta GM`` by ``k_phi`` small-signal,
        ``K_alpha k_phi / (Delta GM)`` [-] (negative for a positive lead: softer).
    """

    name = "phase-lead"
    Options = PhaseLeadOptions

    def __init__(self, problem: ControlProblem, **options: Any) -> None:
        self.options = o = self.Options.parse(self.name, options)
        super().__init__(problem)
        prm = problem.params
        self.u_max = resolve_u_max(problem, o.u_max)
        self.du_max = problem.limits.command_step(problem.Ts)
        use_sea = o.omega == "sea" or (o.omega == "auto" and problem.irregular_sea)
        if use_sea and problem.sea_frequency is not None:
            self.omega = problem.sea_frequency
        elif isinstance(o.omega, float):
            self.omega = o.omega
        else:
            self.omega = prm.natural_frequency
        if isinstance(o.lead_deg, str):
            self.lead = lead_angle(problem, self.omega, self.u_max, o.lead_deg)
        else:
            self.lead = float(from_deg(o.lead_deg))
        self.width = self.omega * float(from_deg(o.roll_sat_deg))
        self._c, self._s = math.cos(self.lead), math.sin(self.lead)
        gain = self.u_max / self.width
        self.k_p, self.k_phi = gain * self._c, -gain * self.omega * self._s
        self.gm_change = prm.K_alpha * self.k_phi / (prm.Delta * prm.c1)

    def _step(self, x: np.ndarray, t: float) -> StepResult:
        s = float(x[1]) * self._c - self.omega * float(x[0]) * self._s
        v = -self.u_max * math.tanh(s / self.width)
        u = limit_command(v, self.u_prev, self.u_max, self.du_max)
        return StepResult(u=u, status=Status.OK, info={"u_unlimited": v, "advanced_rate": s})
