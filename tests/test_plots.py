"""The ride and analysis figures: one unit per quantity, thresholds in the legends, every axis labelled."""

from __future__ import annotations

import matplotlib.pyplot as plt
import pytest

from criteria import get_profile
from service.analysis_plots import analysis_figure
from service.analyze_cmd import analyze
from service.plots import ride_figure
from service.simulation import score_ride


@pytest.fixture(scope="module")
def ride():
    return score_ride("CLRN", 0.4)


def test_ride_panels_use_degrees_rad_per_s2_and_legend_thresholds(ride):
    """Angles and rates in degrees; angular accelerations in rad/s², as Tab. 5.9 and the dashboard."""
    fig = ride_figure(ride.motion, get_profile("default"))
    try:
        axes = fig.axes
        labels = [a.get_ylabel() for a in axes]
        angular = [lab for lab in labels if any(s in lab for s in ("ω", "α", "tilt")) and "ω̇" not in lab]
        assert angular and all("°" in lab and "rad" not in lab for lab in angular), labels
        assert [lab for lab in labels if "ω̇" in lab] == ["ω̇_x [rad/s²]"]
        assert all("[" in lab for lab in labels), labels  # every panel states its unit
        assert not any(a.texts for a in axes)  # no free text at the panel edges to clip
        legends = [t.get_text() for a in axes if a.get_legend() for t in a.get_legend().get_texts()]
        for name, unit in (("ω_th", "°/s"), ("ω̇_th", "rad/s²"), ("δ_O", "m/s²")):
            assert any(t.startswith(f"±{name} = ") and t.endswith(unit) for t in legends), (name, legends)
        assert any(t == "α (right axis)" for t in legends)  # the twin axis's curve is in the panel legend
    finally:
        plt.close(fig)


def test_bode_magnitude_panel_has_an_x_label():
    _, (ride, freq, perception) = analyze("clrn", 0.4)
    fig = analysis_figure(ride, freq, perception)
    try:
        magnitude, phase = fig.axes[0], fig.axes[1]
        assert magnitude.get_xlabel() == phase.get_xlabel() == "ω (rad/s)"
    finally:
        plt.close(fig)
