"""The wave model of the container ship's filter: one shaping filter, three loads.

The loads ``[Y_w, K_w, N_w]`` of :mod:`finroll.plant.son_nomoto.waves` are linear filters of
one long-crested elevation: per component, the sway force and the roll moment are in phase
with the effective wave slope and the yaw moment a quarter period behind it, with gains that
depend on the wavenumber (:func:`~finroll.plant.son_nomoto.waves.load_coefficients`). So the
filter's wave model is **one** shaping filter of the slope with a **3-row output**::

    w' = Ac w + Gc xi,   [Y_w, K_w, N_w]' = Cc w   (Cc: 3 x nw)

designed in two steps:

1. the reference, the effective slope ``alpha`` (the roll moment itself in the narrowband
   sea, which has no other load): the existing designs of :mod:`finroll.estimation.design`
   on its spectrum in encounter frequency (``spectrum``: the shaping filter of ``order``
   fitted by :func:`~finroll.estimation.spectral_fit.fit_shaping_filter`; ``resonator``:
   the resonator at its peak with its variance; ``auto``: the resonator in the narrowband
   sea, whose moment is exactly one, the fit at sea);
2. each load's row ``C_i``: the real least-squares fit, over the band the reference is
   fitted on, of ``C_i (jw I - Ac)^-1 Gc`` to ``rho_i(w) H_ref(jw)`` where
   ``rho_i = S_i,alpha / S_alpha`` is the load's cross-spectrum with the slope over the
   slope's spectrum (complex: ``-j`` for the yaw moment) and ``H_ref`` the fitted reference.

The simplification: the model keeps the part of each load coherent with the slope in
encounter frequency. That is all of it in a beam sea (``w_e = w``) and wherever the
encounter map is one-to-one; where several wave frequencies meet the ship at one encounter
frequency (quartering seas, with speed) the rest is left to the white load noise beside the
model. ``info["loads"]`` states, per load, the sea's variance, the coherent variance, the
model's variance and the RMS of ``log10(model / sea)`` over the fitted band.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from finroll.errors import ScenarioError
from finroll.estimation.spectral_fit import fit_shaping_filter
from finroll.estimation.wave_models import WaveModel, resonator
from finroll.plant.son_nomoto.params import SonNomotoParams
from finroll.plant.son_nomoto.waves import NarrowbandRollSea, ShipIrregularSea, load_coefficients
from finroll.plant.spectra import encounter_frequency, spectrum
from finroll.units import G

__all__ = ["LOAD_NAMES", "ShipLoadSpectra", "design_ship_wave_model", "ship_load_spectra"]

#: The loads, the rows of the wave model's output.
LOAD_NAMES = ("Y_w", "K_w", "N_w")
_GRID_POINTS, _FINE, _FLOOR = 1200, 20000, 1e-3


class ShipLoadSpectra:
    """Spectra of a ship sea's loads on an encounter-frequency grid (the nominal sea).

    Attributes
    ----------
    we : ndarray, shape (n,)
        Uniform grid [rad/s].
    S_ref : ndarray, shape (n,)
        One-sided spectrum of the reference (the slope [rad^2 s/rad], or the roll moment of
        the narrowband sea [N^2 m^2 s/rad]).
    cross : ndarray, shape (3, n), complex
        Cross-spectra of the loads with the reference (the phase of each load against it).
    S : ndarray, shape (3, n)
        One-sided spectra of the loads.
    """

    def __init__(self, we: np.ndarray, S_ref: np.ndarray, cross: np.ndarray, S: np.ndarray):
        self.we, self.S_ref, self.cross, self.S = we, S_ref, cross, S

    @property
    def dw(self) -> float:
        """Grid step [rad/s]."""
        return float(self.we[1] - self.we[0])

    def variances(self) -> np.ndarray:
        """Each load's variance over the grid [N^2, N^2 m^2, N^2 m^2]."""
        return np.asarray(self.S.sum(axis=1) * self.dw)

    def coherent(self) -> np.ndarray:
        """``rho_i`` (module docstring), shape (3, n); 0 where the reference has no power."""
        safe = np.where(self.S_ref > 0.0, self.S_ref, 1.0)
        return np.where(self.S_ref > 0.0, self.cross / safe, 0.0)


def _binned(we: np.ndarray, freq: np.ndarray, power: np.ndarray) -> np.ndarray:
    """Power at ``freq`` as a one-sided spectrum on bins centred on ``we`` (per bin width)."""
    mid = 0.5 * (we[1:] + we[:-1])
    edges = np.concatenate([[0.0], mid, [we[-1] + 0.5 * (we[-1] - we[-2])]])
    real = np.histogram(freq, bins=edges, weights=power.real)[0]
    imag = np.histogram(freq, bins=edges, weights=power.imag)[0] if np.iscomplexobj(power) else 0
    return (real + 1j * imag) / np.diff(edges)


def _nominal(sea: Any, ship: SonNomotoParams) -> tuple[Any, ...]:
    """What a design reads of a sea: its nominal description, never its seed."""
    if isinstance(sea, NarrowbandRollSea):
        narrow = ("speed", "omega", "zeta", "gain", "noise_step", "omega_max")
        return ("narrowband", *(getattr(sea, k) for k in narrow), repr(ship))
    base = sea.sea
    keys = ("Hs", "Tp", "spectrum", "gamma", "heading", "speed", "omega_min", "omega_max")
    return ("irregular", *(getattr(base, k) for k in keys), repr(ship))


_CACHE: dict[tuple[Any, ...], tuple[WaveModel, np.ndarray]] = {}


def ship_load_spectra(sea: Any, ship: SonNomotoParams) -> ShipLoadSpectra:
    """The spectra of ``sea`` (a ship sea) on ``ship`` (module docstring).

    An irregular sea: ``n`` = 1200 points from 0.005 rad/s to 1.05 times the top of its
    encounter band, each load's and the slope's power on a fine grid of 20000 wave
    frequencies over the synthesis band binned on them (as
    :meth:`~finroll.plant.waves.IrregularSea.moment_spectrum`); a component met at a negative
    encounter frequency turns its yaw moment's phase (``sin`` is odd). The narrowband sea:
    its roll moment's spectrum, the reference itself.
    """
    if isinstance(sea, NarrowbandRollSea):
        we = np.linspace(0.005, 1.05 * sea.omega_max, _GRID_POINTS)
        data = ship.data
        scale = 0.5 * data.rho * data.L**3 * sea.speed**2
        S_K = scale**2 * sea.prime_spectrum(we, sea.omega, sea.zeta, sea.gain, sea.noise_step)
        zero = np.zeros_like(we)
        return ShipLoadSpectra(
            we, S_K, np.array([zero, S_K, zero], dtype=complex), np.array([zero, S_K, zero])
        )
    if not isinstance(sea, ShipIrregularSea):
        raise ScenarioError(f"estimator.wave_model: no wave model for a {type(sea).__name__}")
    base = sea.sea
    we = np.linspace(0.005, 1.05 * base.top_frequency, _GRID_POINTS)
    w = np.linspace(base.omega_min, base.omega_max, _FINE)
    k = w**2 / G
    wei = encounter_frequency(w, base.speed, base.heading)
    slope2 = (k * math.sin(base.heading)) ** 2 * spectrum(
        base.spectrum, w, base.Hs, base.Tp, base.gamma
    )
    power = slope2 * (w[1] - w[0])  # slope variance per fine bin
    c = load_coefficients(ship, k, base.heading).astype(complex)
    c[2] *= -1j * np.where(wei >= 0.0, 1.0, -1.0)
    freq = np.abs(wei)
    S_ref = _binned(we, freq, power).real
    cross = np.array([_binned(we, freq, ci * power) for ci in c])
    S = np.array([_binned(we, freq, np.abs(ci) ** 2 * power).real for ci in c])
    return ShipLoadSpectra(we, S_ref, cross, S)


def _reference(
    kind: str, spectra: ShipLoadSpectra, order: int, zeta: float | None, narrowband: Any
) -> WaveModel:
    we, S = spectra.we, spectra.S_ref
    if kind == "spectrum":
        return fit_shaping_filter(we, S, order)
    if kind == "resonator":
        if narrowband is not None:  # the sea's own filter: exact
            return resonator(
                narrowband.omega, float(np.sum(S) * spectra.dw), zeta or narrowband.zeta
            )
        return resonator(float(we[np.argmax(S)]), float(np.sum(S) * spectra.dw), zeta or 0.05)
    raise ScenarioError(
        f"estimator.wave_model = {kind!r} does not work on the container ship (there: auto, "
        "spectrum, resonator, none)"
    )


def _rows(ref: WaveModel, spectra: ShipLoadSpectra) -> tuple[np.ndarray, np.ndarray]:
    """The least-squares rows ``C_i`` (module docstring) and the fitted band's mask."""
    mask = spectra.S_ref >= _FLOOR * spectra.S_ref.max()
    wf = spectra.we[mask]
    eye = np.eye(ref.nw)
    v = np.array([np.linalg.solve(1j * wi * eye - ref.Ac, ref.Gc[:, 0]) for wi in wf])  # (n, nw)
    h_ref = v @ ref.Cc[0]
    target = spectra.coherent()[:, mask] * h_ref  # (3, n)
    M = np.vstack([v.real, v.imag])
    rows = np.array(
        [np.linalg.lstsq(M, np.concatenate([t.real, t.imag]), rcond=None)[0] for t in target]
    )
    return rows, mask


def design_ship_wave_model(
    kind: str, sea: Any, ship: SonNomotoParams, *, order: int = 4, zeta: float | None = None
) -> tuple[WaveModel, np.ndarray]:
    """The wave model ``kind`` of the three loads of ``sea`` on ``ship`` (module docstring).

    Returns
    -------
    model : WaveModel
        ``Cc`` has three rows (``Y_w``, ``K_w``, ``N_w``); no state for ``"none"``.
    variances : ndarray, shape (3,)
        The sea's load variances (zeros in calm water), the scale of the white load noise.

    Raises
    ------
    ScenarioError
        A wave model the ship does not take (``random-walk``), or a wave state in calm water.
    """
    key = (kind, order, zeta, *(_nominal(sea, ship) if sea is not None else ()))
    if key not in _CACHE:
        if len(_CACHE) >= 8:
            _CACHE.pop(next(iter(_CACHE)))
        _CACHE[key] = _design(kind, sea, ship, order, zeta)
    return _CACHE[key]


def _design(
    kind: str, sea: Any, ship: SonNomotoParams, order: int, zeta: float | None
) -> tuple[WaveModel, np.ndarray]:
    narrowband = sea if isinstance(sea, NarrowbandRollSea) else None
    if kind == "auto":
        kind = "none" if sea is None else ("resonator" if narrowband is not None else "spectrum")
    if sea is None:
        if kind != "none":
            raise ScenarioError(f"estimator.wave_model = {kind!r} needs a sea (sea.type = 'none')")
        return _none(), np.zeros(3)
    spectra = ship_load_spectra(sea, ship)
    variances = spectra.variances()
    if kind == "none":
        return _none(), variances
    ref = _reference(kind, spectra, order, zeta, narrowband)
    rows, mask = _rows(ref, spectra)
    model = WaveModel(f"ship-{ref.name}", ref.Ac, ref.Gc, rows, dict(ref.info))
    model.info["reference"] = "roll moment" if narrowband is not None else "effective slope"
    model.info["loads"] = _fit_errors(model, spectra, mask)
    return model, variances


def _none() -> WaveModel:
    return WaveModel("none", np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((3, 0)))


def _fit_errors(model: WaveModel, spectra: ShipLoadSpectra, mask: np.ndarray) -> dict[str, Any]:
    """Per load: sea, coherent and model variances, and the log10 RMS error over the band."""
    out: dict[str, Any] = {}
    dw = spectra.dw
    coherent = np.abs(spectra.coherent()) ** 2 * spectra.S_ref
    for i, name in enumerate(LOAD_NAMES):
        sea_var = float(spectra.S[i].sum() * dw)
        if sea_var <= 0.0:
            out[name] = {"variance_sea": 0.0, "variance_model": 0.0}
            continue
        S_model = model.spectrum(spectra.we, i)
        band = mask & (spectra.S[i] >= _FLOOR * spectra.S[i].max())
        err = np.log10(np.maximum(S_model[band], 1e-300) / spectra.S[i][band])
        out[name] = {
            "variance_sea": sea_var,
            "variance_coherent": float(coherent[i].sum() * dw),
            "variance_model": float(S_model.sum() * dw),
            "log10_rms_err": float(np.sqrt(np.mean(err**2))),
        }
    return out
