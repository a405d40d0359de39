"""The Fig. 5.15 panels of one ride as a PNG (matplotlib, headless Agg backend).

Units, the same as the dashboard's panels: forces in m/s², angles in degrees and angular rates in
°/s, angular accelerations in rad/s² (the unit Tab. 5.9 states ω̇_th in), the surge position S_y
in m on its own axis beside α in degrees; each threshold pair ±x is an entry of its panel's legend
(with its value and unit), never text placed at the panel's edge.

S_y and α share a panel: the two curves often have the same shape, so each axis gets its own
headroom (:data:`SY_ALPHA_HEADROOM`) and its own style, and neither hides the other.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from criteria import CriteriaProfile  # noqa: E402
from mcas.motion import SimulatedMotion  # noqa: E402

SY_ALPHA_HEADROOM = (1.15, 1.9)
"""Each axis of the S_y/α panel spans ± this times its curve's peak: S_y fills its axis, α about half."""


def _symmetric(ax, values: np.ndarray, headroom: float) -> None:
    peak = float(np.max(np.abs(values))) if values.size else 0.0
    if peak > 0 and np.isfinite(peak):
        ax.set_ylim(-headroom * peak, headroom * peak)


def _thresholds(ax, value: float, label: str, unit: str) -> None:
    ax.axhline(value, color="k", ls="--", lw=0.8, label=f"±{label} = {value:.3g} {unit}")
    ax.axhline(-value, color="k", ls="--", lw=0.8)


def ride_figure(m: SimulatedMotion, profile: CriteriaProfile, title: str = ""):
    """The figure of :func:`plot_ride` (the caller closes it)."""
    t = m.t
    fig, axes = plt.subplots(4, 2, figsize=(12, 10), sharex=True)
    ax = axes.ravel()
    ax[0].plot(t, m.f_Vy, "k", lw=1, label="k·f_Vy (target)")
    ax[0].plot(t, m.f_y, "C0", label="f_Sy")
    ax[0].fill_between(t, m.f_Vy - profile.delta_O, m.f_Vy + profile.delta_O, color="0.85",
                       label=f"±δ_O = {profile.delta_O:.3g} m/s²")
    ax[0].set_ylabel("f_y [m/s²]")
    ax[1].plot(t, m.f_Vx, "k", lw=1, label="target")
    ax[1].plot(t, m.f_x, "C1", label="f_Sx")
    _thresholds(ax[1], profile.delta_O, "δ_O", "m/s²")
    ax[1].set_ylabel("f_x [m/s²]")
    ax[2].plot(t, np.rad2deg(m.omega_Vx), "k", lw=1, label="target")
    ax[2].plot(t, np.rad2deg(m.omega_x), "C0", label="ω_Sx")
    _thresholds(ax[2], np.rad2deg(profile.omega_th), "ω_th", "°/s")
    ax[2].set_ylabel("ω_x [°/s]")
    ax[3].plot(t, np.rad2deg(m.omega_Vy), "k", lw=1, label="target")
    ax[3].plot(t, np.rad2deg(m.omega_y), "C1", label="ω_Sy")
    _thresholds(ax[3], np.rad2deg(profile.omega_th), "ω_th", "°/s")
    ax[3].set_ylabel("ω_y [°/s]")
    ax[4].plot(t, m.omega_dot_x, "C0", label="ω̇_Sx")
    _thresholds(ax[4], profile.omega_dot_th, "ω̇_th", "rad/s²")
    ax[4].set_ylabel("ω̇_x [rad/s²]")
    ax[5].plot(t, m.f_Vy, "k", lw=1, label="k·f_Vy")
    ax[5].plot(t, m.a_Sy, "C2", label="a_Sy")
    ax[5].set_ylabel("a_Sy [m/s²]")
    ax[6].plot(t, m.S_y, "C2", lw=2.4, alpha=0.8, label="S_y (left axis)")
    ax[6].set_ylabel("S_y [m]", color="C2")
    _symmetric(ax[6], m.S_y, SY_ALPHA_HEADROOM[0])
    alpha = ax[6].twinx()
    alpha.plot(t, np.rad2deg(m.alpha), "C3", lw=1.2, ls="--", label="α (right axis)")
    alpha.set_ylabel("α [°]", color="C3")
    _symmetric(alpha, np.rad2deg(m.alpha), SY_ALPHA_HEADROOM[1])
    ax[7].plot(t, np.rad2deg(m.phi), "C0", label="φ_S")
    ax[7].plot(t, np.rad2deg(m.theta), "C1", label="θ_S")
    ax[7].set_ylabel("tilt φ, θ [°]")
    for a in ax:
        a.grid(alpha=0.3)
        lines, labels = a.get_legend_handles_labels()
        if a is ax[6]:
            more = alpha.get_legend_handles_labels()
            lines, labels = lines + more[0], labels + more[1]
        a.legend(lines, labels, fontsize=7, loc="lower left")
    for a in axes[-1]:
        a.set_xlabel("t [s]")
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def plot_ride(m: SimulatedMotion, profile: CriteriaProfile, path: str | Path, title: str = "") -> Path:
    """Scaled target vs simulated f_y, f_x, ω_x, ω_y (with thresholds), ω̇_x, a_Sy, S_y/α, φ/θ."""
    fig = ride_figure(m, profile, title)
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
