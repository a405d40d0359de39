"""CSV track import/export (SPEC §2 "Other tracks"): units, synonyms, errors naming row and column,
explicit resampling, round trip."""

from __future__ import annotations

import numpy as np
import pytest

from mcas.errors import McatuneError
from mcas.motion import G
from mcas.tracks import (
    CSVTrackLimits,
    TrackCSVError,
    get_track,
    read_track_csv,
    s_curve,
    write_track_csv,
)
from mcas.tracks.track import Track


def csv_file(tmp_path, text, name="ride.csv"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def rows(n=5, Ts=0.0125, f=lambda t: 0.5 * t, w=None):
    t = (np.arange(n) * Ts).tolist()
    if w is None:
        return "".join(f"{ti!r},{f(ti)!r}\n" for ti in t)
    return "".join(f"{ti!r},{f(ti)!r},{w(ti)!r}\n" for ti in t)


# --- good files ------------------------------------------------------------------------------------------

def test_minimal_file_defaults(tmp_path):
    tr = read_track_csv(csv_file(tmp_path, "t[s],f_y[m/s^2]\n" + rows()))
    assert isinstance(tr, Track)
    assert tr.name == "ride"
    assert tr.n == 5 and tr.Ts == pytest.approx(0.0125)
    assert np.allclose(tr.f_y, 0.5 * tr.t)
    assert np.all(tr.omega_x == 0) and np.all(tr.omega_z == 0)
    assert tr.path is None
    assert any("omega_x = 0" in a for a in tr.assumptions)
    assert any("omega_z = 0" in a for a in tr.assumptions)


def test_name_override_and_text_input():
    text = "t[s],f_y[m/s^2],omega_x[rad/s]\n" + rows(w=lambda t: 0.1)
    tr = read_track_csv(text, name="from-text")
    assert tr.name == "from-text"
    assert np.allclose(tr.omega_x, 0.1)
    assert read_track_csv(text).name == "csv"


def test_unit_g_and_deg_per_s_convert(tmp_path):
    text = "t[s], a_y [g] ,omega_x[deg/s]\n0,1.0,90\n0.0125,-2.0,-180\n0.025,0,0\n"
    tr = read_track_csv(csv_file(tmp_path, text))
    assert np.allclose(tr.f_y, [G, -2 * G, 0.0])
    assert G == 9.81
    assert np.allclose(tr.omega_x, [np.pi / 2, -np.pi, 0.0])
    joined = " ".join(tr.assumptions)
    assert "'a_y' read as 'f_y'" in joined
    assert "[g]" in joined and "[deg/s]" in joined


def test_time_in_ms_and_any_column_order(tmp_path):
    text = "omega_x[rad/s],f_y[m/s^2],t[ms]\n0.2,1.5,0\n0.2,1.5,10\n0.2,1.5,20\n"
    tr = read_track_csv(csv_file(tmp_path, text))
    assert np.allclose(tr.t, [0.0, 0.01, 0.02])
    assert np.allclose(tr.f_y, 1.5) and np.allclose(tr.omega_x, 0.2)


def test_comments_and_blank_lines_are_skipped(tmp_path):
    text = "# exported by a logger\n\nt[s],f_y[m/s^2]\n0,0\n\n0.0125,1\n# note\n0.025,2\n"
    tr = read_track_csv(csv_file(tmp_path, text))
    assert np.allclose(tr.f_y, [0, 1, 2])


def test_matching_ts_is_accepted_without_resampling(tmp_path):
    tr = read_track_csv(csv_file(tmp_path, "t[s],f_y[m/s^2]\n" + rows()), Ts=0.0125)
    assert tr.n == 5
    assert not any("resampled" in a for a in tr.assumptions)


def test_limits_are_overridable(tmp_path):
    path = csv_file(tmp_path, "t[s],f_y[m/s^2]\n0,31\n0.0125,0\n0.025,0\n")
    with pytest.raises(TrackCSVError):
        read_track_csv(path)
    assert read_track_csv(path, limits=CSVTrackLimits(max_abs_f_y=50.0)).f_y[0] == 31.0


# --- bad files: every error names row and column ---------------------------------------------------------

HEADER = "t[s],f_y[m/s^2],omega_x[rad/s]\n"

BAD = {
    # case: (text, row, column, message fragment)
    "empty": ("", None, None, "empty"),
    "only comments": ("# nothing\n\n", None, None, "empty"),
    "missing header": ("0,0,0\n0.0125,1,0\n", None, "0", "missing header"),
    "missing f_y": ("t[s],omega_x[rad/s]\n0,0\n0.0125,0\n", None, "f_y", "missing required column"),
    "missing t": ("f_y[m/s^2]\n0\n1\n", None, "t", "missing required column"),
    "duplicate column": ("t[s],f_y[m/s^2],f_y[m/s^2]\n0,0,0\n0.0125,0,0\n", None, "f_y", "duplicate"),
    "duplicate synonym": ("t[s],f_y[m/s^2],a_y[g]\n0,0,0\n0.0125,0,0\n", None, "a_y", "synonym"),
    "unknown column": ("t[s],f_y[m/s^2],f_z[m/s^2]\n0,0,0\n0.0125,0,0\n", None, "f_z", "unknown column"),
    "unknown unit": ("t[s],f_y[km/h]\n0,0\n0.0125,0\n", None, "f_y", "unknown unit [km/h]"),
    "unknown omega unit": ("t[s],f_y[m/s^2],omega_x[rpm]\n0,0,0\n0.0125,0,0\n", None, "omega_x",
                           "unknown unit"),
    "no unit": ("t[s],f_y\n0,0\n0.0125,0\n", None, "f_y", "name[unit]"),
    "unparsable": (HEADER + "0,0,0\n0.0125,0,0\n0.025,abc,0\n", 3, "f_y", "not a number: 'abc'"),
    "nan": (HEADER + "0,0,0\n0.0125,0,nan\n0.025,0,0\n", 2, "omega_x", "value nan is not finite"),
    "inf": (HEADER + "0,inf,0\n0.0125,0,0\n", 1, "f_y", "not finite"),
    "missing cell": (HEADER + "0,0,0\n0.0125,0\n0.025,0,0\n", 2, "omega_x", "2 cells"),
    "non-monotonic": (HEADER + "0,0,0\n0.0125,0,0\n0.025,0,0\n0.0125,0,0\n", 4, "t",
                      "not strictly increasing: 0.0125 after 0.025"),
    "repeated time": (HEADER + "0,0,0\n0.0125,0,0\n0.0125,0,0\n0.025,0,0\n", 3, "t", "not strictly"),
    "gap": (HEADER + "0,0,0\n0.0125,0,0\n0.025,0,0\n0.05,0,0\n0.0625,0,0\n", 4, "t", "gap in time"),
    "jitter": (HEADER + "0,0,0\n0.0125,0,0\n0.0251,0,0\n0.0375,0,0\n0.05,0,0\n", 3, "t", "non-uniform time"),
    "one row": (HEADER + "0,0,0\n", 1, "t", "at least 3 samples"),
    "two rows": (HEADER + "0,0,0\n0.0125,0,0\n", 2, "t", "at least 3 samples"),
    "no rows": (HEADER, None, "t", "at least 3 samples"),
    "absurd f_y": (HEADER + "0,0,0\n0.0125,-30.5,0\n", 2, "f_y", "absurd value"),
    "absurd f_y in g": ("t[s],f_y[g]\n0,0\n0.0125,0\n0.025,3.1\n", 3, "f_y", "absurd value"),
    "absurd omega_x": (HEADER + "0,0,7.0\n0.0125,0,0\n", 1, "omega_x", "absurd value"),
    "absurd omega_x deg/s": ("t[s],f_y[m/s^2],omega_x[deg/s]\n0,0,0\n0.0125,0,400\n", 2, "omega_x", "absurd"),
}


@pytest.mark.parametrize("case", list(BAD))
def test_bad_csv_names_row_and_column(tmp_path, case):
    text, row, column, fragment = BAD[case]
    with pytest.raises(TrackCSVError) as err:
        read_track_csv(csv_file(tmp_path, text))
    e = err.value
    assert isinstance(e, McatuneError)
    assert e.row == row
    assert e.column == column
    msg = str(e)
    assert fragment in msg
    assert "ride.csv" in msg
    if row is not None:
        assert f"data row {row}" in msg
        assert f"line {row + 1}" in msg      # header on line 1, no blank lines in these cases
    if column is not None:
        assert repr(column) in msg


def test_error_line_numbers_count_skipped_lines(tmp_path):
    text = "# comment\n" + HEADER + "\n0,0,0\n0.0125,x,0\n"
    with pytest.raises(TrackCSVError) as err:
        read_track_csv(csv_file(tmp_path, text))
    assert (err.value.row, err.value.line, err.value.column) == (2, 5, "f_y")


def test_absurd_bound_is_inclusive_at_30(tmp_path):
    tr = read_track_csv(csv_file(tmp_path, HEADER + "0,30,0\n0.0125,-30,0\n0.025,0,0\n"))
    assert np.allclose(tr.f_y, [30, -30, 0])
    in_g = "t[s],f_y[g]\n0,3.0\n0.0125,0\n0.025,0\n"
    assert read_track_csv(csv_file(tmp_path, in_g)).f_y[0] == pytest.approx(29.43)


def test_tiny_time_rounding_is_tolerated(tmp_path):
    # relative step error 4e-7 < 1e-6: printed-with-rounding times are accepted as uniform
    text = HEADER + "0,0,0\n0.0125,0,0\n0.025000005,0,0\n0.0375,0,0\n"
    assert read_track_csv(csv_file(tmp_path, text)).n == 4


# --- sample time and resampling --------------------------------------------------------------------------

def test_other_ts_without_resample_is_an_error(tmp_path):
    path = csv_file(tmp_path, "t[s],f_y[m/s^2]\n" + rows(Ts=0.02))
    with pytest.raises(TrackCSVError) as err:
        read_track_csv(path, Ts=0.0125)
    assert err.value.column == "t"
    assert "resample=True" in str(err.value)
    with pytest.raises(TrackCSVError, match="resample=True"):
        get_track(str(path), Ts=0.0125)


def test_resample_needs_ts_and_ts_must_be_positive(tmp_path):
    path = csv_file(tmp_path, "t[s],f_y[m/s^2]\n" + rows())
    with pytest.raises(McatuneError, match="Ts"):
        read_track_csv(path, resample=True)
    with pytest.raises(McatuneError, match="Ts"):
        read_track_csv(path, Ts=-0.01)


def test_resampling_is_linear_and_reported(tmp_path):
    # f_y = 2t + 1 sampled at 20 ms over 1 s; linear interpolation reproduces it exactly
    path = csv_file(tmp_path, "t[s],f_y[m/s^2],omega_x[rad/s]\n"
                    + rows(n=51, Ts=0.02, f=lambda t: 2 * t + 1, w=lambda t: -t))
    tr = read_track_csv(path, Ts=0.0125, resample=True)
    assert tr.n == 81                          # 0 … 1.0 s in 12.5 ms steps
    assert tr.Ts == pytest.approx(0.0125)
    assert tr.t[-1] == pytest.approx(1.0)
    assert np.allclose(tr.f_y, 2 * tr.t + 1, atol=1e-12)
    assert np.allclose(tr.omega_x, -tr.t, atol=1e-12)
    report = [a for a in tr.assumptions if "resampled" in a]
    assert report
    for fragment in ("Ts = 0.02 s", "Ts = 0.0125 s", "51 samples", "81 samples", "linear"):
        assert fragment in report[0]
    via_registry = get_track(str(path), Ts=0.0125, resample=True)
    assert np.array_equal(via_registry.f_y, tr.f_y)


def test_resampling_a_non_multiple_duration_stops_inside_the_file(tmp_path):
    path = csv_file(tmp_path, "t[s],f_y[m/s^2]\n" + rows(n=4, Ts=0.01))   # 0 … 0.03 s
    tr = read_track_csv(path, Ts=0.0125, resample=True)
    assert np.allclose(tr.t, [0.0, 0.0125, 0.025])


# --- round trip ------------------------------------------------------------------------------------------

def test_round_trip_s_curve_is_exact(tmp_path):
    original = s_curve()
    path = write_track_csv(original, tmp_path / "s.csv")
    back = read_track_csv(path)
    assert back.name == "s"
    assert np.array_equal(back.t, original.t)
    assert np.array_equal(back.f_y, original.f_y)
    assert np.array_equal(back.omega_x, original.omega_x)
    assert path.read_text().splitlines()[0] == "t[s],f_y[m/s^2],omega_x[rad/s]"


def test_round_trip_random_values_is_exact(tmp_path):
    rng = np.random.default_rng(7)
    t = 3.0 + np.arange(200) * 0.004
    track = Track(name="r", t=t, f_y=rng.uniform(-20, 20, t.size), omega_x=rng.uniform(-1, 1, t.size),
                  omega_z=np.zeros_like(t))
    back = read_track_csv(write_track_csv(track, tmp_path / "r.csv"))
    assert np.array_equal(back.t, track.t)
    assert np.array_equal(back.f_y, track.f_y)
    assert np.array_equal(back.omega_x, track.omega_x)


def test_resample_at_the_file_ts_is_a_reported_no_op(tmp_path):
    path = csv_file(tmp_path, "t[s],f_y[m/s^2]\n" + rows())
    tr = read_track_csv(path, Ts=0.0125, resample=True)
    assert np.array_equal(tr.t, read_track_csv(path).t)
    assert any("already at Ts = 0.0125 s" in a for a in tr.assumptions)
