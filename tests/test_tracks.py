"""Geometry of the built-in tracks (SPEC §2, thesis 5.4.1, A.4) and the track registry."""

from __future__ import annotations

import numpy as np
import pytest

from mcas.errors import McatuneError
from mcas.tracks import (
    TRACKS,
    CornerParams,
    DoubleLaneChangeParams,
    LaneChangeParams,
    ManoeuvreError,
    SCurveParams,
    SlalomParams,
    SmoothSCurveParams,
    corner,
    double_lane_change,
    get_track,
    lane_change,
    s_curve,
    s_curve_smooth,
    slalom,
    track_names,
    write_track_csv,
)

V = 3.6
TS = 0.0125
DL = V * TS


def path_length(track, mask):
    """Arc length of the XY polyline over the samples selected by ``mask`` (contiguous)."""
    idx = np.flatnonzero(mask)
    x, y = track.path.x[idx], track.path.y[idx]
    return float(np.sum(np.hypot(np.diff(x), np.diff(y))))


# --- default s-curve -------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def sc():
    return s_curve()


def test_s_curve_grid(sc):
    assert sc.n == 3571
    assert sc.Ts == pytest.approx(TS, rel=1e-12)
    assert sc.duration == pytest.approx(44.625, abs=1e-9)
    assert np.allclose(np.diff(sc.t), TS, rtol=0, atol=1e-12)


def test_s_curve_peak_and_hand_computed_segments(sc):
    assert np.max(np.abs(sc.f_y)) == pytest.approx(2.575, rel=1e-12)
    p = SCurveParams()
    assert p.plateau == pytest.approx(np.pi * 3.6 / 2.575 - 1.25, rel=1e-12)
    assert p.plateau == pytest.approx(3.142, abs=1e-3)
    assert p.gap == pytest.approx(8.841, abs=1e-3)
    # peak lateral jerk A / t_r = 2.06 m/s^3 (SPEC §2)
    assert np.max(np.abs(np.diff(sc.f_y))) / TS == pytest.approx(2.575 / 1.25, rel=1e-9)


def test_s_curve_heading_pi_per_hairpin(sc):
    h = sc.path.heading
    assert h.max() == pytest.approx(np.pi, abs=1e-9)
    # between the hairpins the heading stays at pi (the straight of the S)
    middle = (sc.t > 12.0 + 2 * 1.25 + SCurveParams().plateau + 0.1) & (sc.t < 12.0 + 20.125 / 2)
    assert np.allclose(h[middle], np.pi, atol=1e-9)
    assert h[-1] == pytest.approx(0.0, abs=1e-9)
    assert h.min() >= -1e-9   # left then right: never turns the other way past 0


def test_s_curve_straights_have_zero_curvature_and_thesis_lengths(sc):
    entering = sc.t <= 12.0 + 1e-9
    exiting = sc.t >= 44.625 - 12.5 - 1e-9
    assert np.all(sc.path.kappa[entering] == 0)
    assert np.all(sc.path.kappa[exiting] == 0)
    assert path_length(sc, entering) == pytest.approx(43.2, abs=1e-9)
    assert path_length(sc, exiting) == pytest.approx(45.0, abs=1e-9)
    # curvature is non-zero right after the entering straight and right before the exit
    assert sc.path.kappa[np.flatnonzero(entering)[-1] + 1] != 0
    assert sc.path.kappa[np.flatnonzero(exiting)[0] - 1] != 0


def test_s_curve_kinematics(sc):
    p = sc.path
    assert np.allclose(np.hypot(p.v_x, p.v_y), V, rtol=1e-12)
    assert np.allclose(p.kappa, sc.f_y / V**2)
    assert np.allclose(sc.omega_z, V * p.kappa)
    assert np.all(sc.omega_x == 0)
    assert path_length(sc, np.ones(sc.n, bool)) == pytest.approx((sc.n - 1) * DL, rel=1e-12)
    # exit straight parallel to the entry: v_y back to 0, v_x back to +v
    assert p.v_x[-1] == pytest.approx(V) and p.v_y[-1] == pytest.approx(0.0, abs=1e-9)


# --- smooth s-curve --------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def smooth():
    return s_curve_smooth()


def test_smooth_same_grid_and_straights(sc, smooth):
    assert smooth.n == sc.n and np.array_equal(smooth.t, sc.t)
    entering = smooth.t <= 12.0 + 1e-9
    exiting = smooth.t >= 32.125 - 1e-9
    assert np.all(smooth.f_y[entering] == 0) and np.all(smooth.f_y[exiting] == 0)
    assert path_length(smooth, entering) == pytest.approx(43.2, abs=1e-9)
    assert path_length(smooth, exiting) == pytest.approx(45.0, abs=1e-9)


def test_smooth_heading_pi_per_hairpin_and_peak(smooth):
    amplitude = 4 * np.pi * V / 20.125
    assert SmoothSCurveParams().amplitude == pytest.approx(amplitude)
    assert amplitude == pytest.approx(2.2479, abs=1e-4)
    assert np.max(np.abs(smooth.f_y)) == pytest.approx(amplitude, rel=1e-4)
    h = smooth.path.heading
    assert h.max() == pytest.approx(np.pi, abs=1e-9)
    assert h[np.argmin(np.abs(smooth.t - (12.0 + 20.125 / 2)))] == pytest.approx(np.pi, abs=1e-9)
    assert h[-1] == pytest.approx(0.0, abs=1e-9)


def test_smooth_profile_shape(smooth):
    amplitude = SmoothSCurveParams().amplitude
    tau = (smooth.t - 12.0) / 20.125
    inside = (tau >= 0) & (tau <= 1)
    s = np.sin(2 * np.pi * tau[inside])
    assert np.allclose(smooth.f_y[inside], amplitude * s * np.abs(s), atol=1e-12)
    # zero jerk at the ends of the S: the first sample inside is tiny, unlike the clothoid's
    first = np.flatnonzero(smooth.f_y)[0]
    assert abs(smooth.f_y[first]) < 1e-4 * amplitude
    assert np.max(np.abs(np.diff(smooth.f_y))) < np.max(np.abs(np.diff(s_curve().f_y)))


def test_smooth_peak_override_keeps_thesis_peak():
    tr = s_curve_smooth(SmoothSCurveParams(peak=2.575))
    assert np.max(np.abs(tr.f_y)) == pytest.approx(2.575, rel=1e-4)
    assert tr.path.heading.max() == pytest.approx(2.575 * 20.125 / (4 * V), abs=1e-9)
    assert tr.path.heading[-1] == pytest.approx(0.0, abs=1e-9)
    assert "2.5750" in tr.assumptions[0]


@pytest.mark.parametrize("field, value", [("v", 0.0), ("s_curve", -1.0), ("Ts", np.nan), ("peak", -2.0),
                                          ("straight_in", -1.0)])
def test_smooth_bad_params_name_field(field, value):
    with pytest.raises(McatuneError, match=field):
        SmoothSCurveParams(**{field: value})


# --- manoeuvres ------------------------------------------------------------------------------------------

def test_lane_change_end_state_and_hand_computed_peak():
    p = LaneChangeParams()
    tr = lane_change(p)
    assert tr.path.heading[-1] == pytest.approx(0.0, abs=1e-12)
    assert tr.path.y[-1] == pytest.approx(p.offset, abs=1e-9)
    assert tr.path.heading.min() >= -1e-12          # always turning towards the new lane
    assert tr.f_y[0] == 0 and tr.f_y[-1] == 0
    assert tr.duration == pytest.approx(p.straight_in + p.length / p.v + p.straight_out, abs=TS)
    # small-angle hand value: y(T) = A·T²/(2π) for a = A sin(2πt/T)
    T = p.length / p.v
    assert np.max(np.abs(tr.f_y)) == pytest.approx(2 * np.pi * p.offset / T**2, rel=0.01)
    assert np.allclose(tr.omega_z, tr.f_y / p.v)


def test_lane_change_to_the_right_mirrors():
    left, right = lane_change(LaneChangeParams(offset=2.0)), lane_change(LaneChangeParams(offset=-2.0))
    assert right.path.y[-1] == pytest.approx(-2.0, abs=1e-9)
    assert np.allclose(right.f_y, -left.f_y)


def test_lane_change_unreachable_offset_is_an_error():
    with pytest.raises(ManoeuvreError, match="offset"):
        lane_change(LaneChangeParams(offset=60.0, length=50.0))


@pytest.mark.parametrize("field, value", [("v", -1.0), ("length", 0.0), ("straight_out", -2.0),
                                          ("offset", np.inf)])
def test_lane_change_bad_params_name_field(field, value):
    with pytest.raises(ManoeuvreError, match=f"LaneChangeParams.{field}"):
        LaneChangeParams(**{field: value})


def test_lane_change_too_short_for_ts():
    with pytest.raises(ManoeuvreError, match="LaneChangeParams.length"):
        lane_change(LaneChangeParams(length=0.5))


def test_double_lane_change_sections_and_end_state():
    p = DoubleLaneChangeParams()
    tr = double_lane_change(p)
    s = (tr.t - p.straight_in) * p.v       # distance from the start of section 1
    side = (s > 15 + 30 + 0.5) & (s < 15 + 30 + 25 - 0.5)
    assert np.allclose(tr.path.y[side], p.offset, atol=1e-9)
    assert np.allclose(tr.path.heading[side], 0.0, atol=1e-12)
    assert np.all(tr.f_y[side] == 0)
    entry = (s >= -1e-9) & (s < 15 - 0.2)
    assert np.all(tr.f_y[entry] == 0) and np.allclose(tr.path.y[entry], 0.0, atol=1e-12)
    assert tr.path.heading[-1] == pytest.approx(0.0, abs=1e-12)
    assert tr.path.y[-1] == pytest.approx(0.0, abs=1e-9)
    # the shorter return lane change needs the larger peak (∝ 1/L²)
    out_peak = np.max(np.abs(tr.f_y[s < 15 + 30 + 1]))
    back_peak = np.max(np.abs(tr.f_y[s > 15 + 30 + 25 - 1]))
    assert back_peak / out_peak == pytest.approx((30 / 25) ** 2, rel=0.02)
    assert np.max(np.abs(tr.f_y)) < 30.0


def test_slalom_passes_every_cone_and_exits_on_the_entry_line():
    p = SlalomParams()
    tr = slalom(p)
    n_lobe = round(p.cone_spacing / p.v / TS)
    start = round(p.straight_in / TS)
    y, h = tr.path.y, tr.path.heading
    weave = y[start + n_lobe: start + (p.n_cones + 1) * n_lobe + 1]
    y_line = (weave.max() + weave.min()) / 2      # cone line midway between the extremes
    weave = weave - y_line
    assert np.max(np.abs(weave)) == pytest.approx(p.amplitude, abs=1e-9)
    assert -np.min(weave) == pytest.approx(p.amplitude, abs=1e-9)
    cones = weave[((np.arange(p.n_cones) + 0.5) * n_lobe).astype(int)]   # mid-lobe samples
    assert np.allclose(np.abs(cones), p.amplitude, rtol=2e-3)
    assert np.all(np.sign(cones) == (-1.0) ** np.arange(p.n_cones))   # alternate sides, first left
    assert y_line == pytest.approx(np.pi / 2 * p.amplitude, rel=0.05)  # small-angle offset of the cone line
    assert h[-1] == pytest.approx(0.0, abs=1e-12)
    assert y[-1] == pytest.approx(0.0, abs=1e-9)
    # heading oscillates symmetrically about 0 in the weave
    hw = h[start + n_lobe: start + (p.n_cones + 1) * n_lobe]
    assert hw.max() == pytest.approx(-hw.min(), rel=1e-6)


@pytest.mark.parametrize("n_cones", [4, 1, 2.5])
def test_slalom_bad_cone_count_rejected(n_cones):
    with pytest.raises(ManoeuvreError, match="SlalomParams.n_cones"):
        SlalomParams(n_cones=n_cones)


def test_slalom_other_amplitude():
    tr = slalom(SlalomParams(amplitude=0.5, n_cones=3))
    weave = tr.path.y[400 + 144: 400 + 4 * 144 + 1]
    assert np.ptp(weave) / 2 == pytest.approx(0.5, abs=1e-9)
    assert tr.path.y[-1] == pytest.approx(0.0, abs=1e-9)


def test_corner_heading_radius_and_clothoids():
    p = CornerParams()
    tr = corner(p)
    assert tr.path.heading[-1] == pytest.approx(p.turn_angle, abs=1e-6)
    assert np.max(tr.path.kappa) == pytest.approx(1 / p.radius, rel=1e-12)
    arc = np.isclose(tr.path.kappa, 1 / p.radius, rtol=1e-12, atol=0)
    assert np.sum(arc) * TS == pytest.approx(p.arc_length / p.v, abs=2 * TS)
    # every arc point is at distance R from one centre (left normal of the heading)
    h, x, y = tr.path.heading[arc], tr.path.x[arc], tr.path.y[arc]
    cx, cy = x - p.radius * np.sin(h), y + p.radius * np.cos(h)
    assert np.ptp(cx) < 2 * p.v * TS and np.ptp(cy) < 2 * p.v * TS
    # clothoid: curvature linear in time (= in path length) from 0 to 1/R over L_c / v
    t_c = p.clothoid_length / p.v
    ramp = (tr.t > p.straight_in) & (tr.t < p.straight_in + t_c)
    assert np.allclose(tr.path.kappa[ramp], (tr.t[ramp] - p.straight_in) / t_c / p.radius, atol=1e-12)
    assert tr.f_y[-1] == 0 and tr.f_y[0] == 0


def test_corner_right_turn_and_bad_clothoid():
    tr = corner(CornerParams(turn_angle=-np.pi / 3))
    assert tr.path.heading[-1] == pytest.approx(-np.pi / 3, abs=1e-6)
    assert np.all(tr.f_y <= 0)
    with pytest.raises(ManoeuvreError, match="CornerParams.clothoid_length"):
        CornerParams(radius=10.0, clothoid_length=20.0, turn_angle=1.0)
    with pytest.raises(ManoeuvreError, match="CornerParams.radius"):
        CornerParams(radius=0.0)


# --- registry --------------------------------------------------------------------------------------------

def test_registry_names():
    assert track_names() == ("s-curve", "s-curve-smooth", "lane-change", "double-lane-change", "slalom",
                             "corner", "iso-double-lane-change", "roundabout", "highway-lane-change",
                             "country-road")
    with pytest.raises(TypeError):
        TRACKS["x"] = TRACKS["s-curve"]  # read-only


@pytest.mark.parametrize("name", list(TRACKS))
def test_every_builtin_exposes_the_same_object(name):
    tr = get_track(name)
    assert tr.name == name
    assert tr.Ts == pytest.approx(TS)
    for arr in (tr.f_y, tr.omega_x, tr.omega_z, tr.path.x, tr.path.y, tr.path.kappa, tr.path.v_x,
                tr.path.v_y):
        assert arr.shape == tr.t.shape and np.all(np.isfinite(arr))
    assert tr.assumptions and all(isinstance(a, str) for a in tr.assumptions)
    assert tr.f_y[0] == 0 and tr.f_y[-1] == 0


def test_get_track_other_ts_and_overrides():
    tr = get_track("s-curve", Ts=0.01)
    assert tr.Ts == pytest.approx(0.01) and tr.duration == pytest.approx(44.625, abs=0.01)
    assert TRACKS["corner"](radius=50.0).path.kappa.max() == pytest.approx(1 / 50.0)


def test_get_track_unknown_name_lists_known():
    with pytest.raises(McatuneError) as err:
        get_track("loop-the-loop")
    for name in track_names():
        assert name in str(err.value)


def test_get_track_reads_csv(tmp_path):
    path = write_track_csv(get_track("lane-change"), tmp_path / "my_ride.csv")
    tr = get_track(str(path))
    assert tr.name == "my_ride" and tr.path is None
    assert np.array_equal(tr.f_y, get_track("lane-change").f_y)
