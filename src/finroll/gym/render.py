"""The picture of an episode: roll and fin angle against time, as an RGB array (matplotlib)."""

from __future__ import annotations

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from finroll.simulation.loop import TruthLoop
from finroll.units import to_deg

__all__ = ["episode_image"]


def episode_image(loop: TruthLoop, width_px: int = 640, height_px: int = 360) -> np.ndarray:
    """The episode of ``loop`` so far: roll [deg] and fin angle [deg] against time [s].

    Returns
    -------
    ndarray of uint8, shape (height_px, width_px, 3)
    """
    k = loop.k
    t, x = loop.t[: k + 1], loop.x[: k + 1]
    fig = Figure(figsize=(width_px / 100, height_px / 100), dpi=100)
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    ax.plot(t, to_deg(x[:, 0]), label="roll [deg]")
    ax.plot(t, to_deg(x[:, 2]), label="fin angle [deg]")
    ax.set_xlim(0.0, loop.t[-1])
    ax.set_xlabel("t [s]")
    ax.legend(loc="upper right")
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    canvas.draw()
    rgba = np.asarray(canvas.buffer_rgba())
    return np.ascontiguousarray(rgba[..., :3])
