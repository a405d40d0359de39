"""The ``mcatune analyze`` figure: Bode of HP, LP, HP + LP (Fig. 5.5 style), Sinacori/Schroeder
chart with the MCA's point, and perceived vs target lateral specific force and roll rate."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402


def _sinacori_chart(ax, point: Any) -> None:
    b = point.boundaries
    ax.add_patch(Rectangle((0, 0), b.gain_max, 100, color="#f4c7c3", label="low"))
    ax.add_patch(Rectangle((b.medium_gain_min, 0), b.gain_max - b.medium_gain_min, b.medium_phase_deg,
                           color="#fce8b2", label="medium"))
    ax.add_patch(Rectangle((b.high_gain_min, 0), b.gain_max - b.high_gain_min, b.high_phase_deg,
                           color="#b7e1cd", label="high"))
    ax.plot([min(point.gain, 1.2)], [min(abs(point.phase_deg), 100)], "ko")
    ax.annotate(f"{point.mca}: {point.region}", (min(point.gain, 1.2), min(abs(point.phase_deg), 100)),
                textcoords="offset points", xytext=(6, 6), fontsize=8)
    ax.set_xlim(0, 1.2)
    ax.set_ylim(0, 100)
    ax.set_xlabel(f"gain k·|HP| at {b.frequency:g} rad/s")
    ax.set_ylabel(f"phase distortion of HP at {b.frequency:g} rad/s (deg)")
    ax.set_title("Sinacori/Schroeder (5.2.3a)", fontsize=9)
    ax.legend(fontsize=7, loc="upper left")


def analysis_figure(ride: Any, freq: Any, perception: Any):
    """The figure of :func:`plot_analysis` (the caller closes it)."""
    fig, axes = plt.subplots(2, 2, figsize=(12, 8))
    ax = axes.ravel()
    if freq is not None:
        b = freq.bode
        for which, style, label in (("hp", "C0", "HP"), ("lp", "C1", "LP"), ("total", "k", "HP + LP")):
            ax[0].semilogx(b.omega, b.magnitude_db(which), style, label=label)
            ax[1].semilogx(b.omega, b.phase_deg(which), style, label=label)
        ax[0].axhline(0.0, color="0.5", ls="--", lw=0.8)
        ax[0].set_ylabel("magnitude (dB)")
        ax[0].set_xlabel("ω (rad/s)")
        ax[0].set_ylim(max(-40.0, float(np.min(b.magnitude_db("total"))) - 10.0), 10.0)
        ax[0].set_title(f"{freq.paths.mca}: specific-force path (eq. 5.1, Fig. 5.5)", fontsize=9)
        ax[1].set_ylabel("phase (deg)")
        ax[1].set_xlabel("ω (rad/s)")
        for a in ax[:2]:
            a.grid(True, which="both", lw=0.3)
            a.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=3, frameon=False)
        _sinacori_chart(ax[2], freq.sinacori)
    else:
        for a in ax[:3]:
            a.text(0.5, 0.5, f"{ride.spec.name}: not a linear time-invariant MCA", ha="center", va="center",
                   transform=a.transAxes, fontsize=9)
            a.set_axis_off()
    t = ride.motion.t
    fy = perception.channel("f_y")
    ax[3].plot(t, ride.motion.f_Vy, "0.6", lw=0.8, label="k·f_Vy")
    ax[3].plot(t, fy.perceived_target, "k", lw=1, label="perceived target")
    ax[3].plot(t, fy.perceived_simulated, "C0", lw=1, label="perceived simulated")
    for v in (fy.threshold, -fy.threshold):
        ax[3].plot(t, fy.perceived_target + v, "k:", lw=0.6)
    ax[3].set_xlabel("t (s)")
    ax[3].set_ylabel("f_y (m/s²)")
    ax[3].set_title(f"perceived lateral specific force ({fy.model}), max error {fy.perceived_max:.2f} δ",
                    fontsize=9)
    ax[3].legend(fontsize=7)
    fig.suptitle(f"{ride.spec.name} on {ride.track.name}, k = {ride.k:g}, MF = {ride.report.MF}")
    fig.tight_layout()
    return fig


def plot_analysis(ride: Any, freq: Any, perception: Any, path: str | Path) -> Path:
    """Write the analysis panels; the frequency panels are omitted for a non-LTI MCA."""
    fig = analysis_figure(ride, freq, perception)
    out = Path(path)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
