"""The compiled-kernel helper and the kernels against plain-Python references."""

from __future__ import annotations

import numpy as np
import pytest
from numba.core import caching

from mcas.blocks.slew import RateLimiterState, rate_limit
from mcas.kernels import compiled


def _double(x):
    return 2.0 * x


def test_compiled_falls_back_to_in_memory_when_no_cache_location_is_writable(monkeypatch):
    monkeypatch.setattr(caching.CacheImpl, "_locator_classes", [])
    with pytest.raises(RuntimeError, match="no locator"):  # what numba itself does
        from numba import njit

        njit(cache=True)(_double)
    f = compiled(_double)
    assert f(3.0) == 6.0
    assert f._cache.__class__.__name__ == "NullCache"


def test_compiled_caches_on_disk_where_it_can():
    f = compiled(_double)
    assert f(1.5) == 3.0
    assert f._cache.__class__.__name__ == "FunctionCache"


def test_rate_limit_kernel_equals_the_stepper():
    u = np.random.default_rng(0).normal(size=500).cumsum()
    st = RateLimiterState(0.7, 0.0125, x0=0.2)
    np.testing.assert_array_equal(rate_limit(u, 0.7, 0.0125, x0=0.2), [st.step(v) for v in u])


# ---------------------------------------------------------------------------------------------
# numpy's arithmetic, bit for bit (mcas.kernels.arrays, criteria.kernels)

RNG = np.random.default_rng(7)
LENGTHS = (3, 7, 8, 9, 127, 128, 129, 255, 256, 1000, 3571, 20001)


def _signal(n: int) -> np.ndarray:
    return RNG.standard_normal(n) * 10.0 ** RNG.uniform(-3, 3, n)


@pytest.mark.parametrize("n", LENGTHS)
def test_array_kernels_equal_numpy_bit_for_bit(n):
    from mcas.kernels.arrays import (
        cumulative_trapezoid,
        first_nonfinite,
        gradient,
        gradient_columns,
        total,
        unwrap,
    )

    x = _signal(n)
    assert total(x) == np.sum(x) and total(x) / n == np.mean(x)
    np.testing.assert_array_equal(gradient(x, 0.0125), np.gradient(x, 0.0125, edge_order=2))
    cols = np.column_stack((x, x[::-1], 2 * x))
    np.testing.assert_array_equal(gradient_columns(cols, 0.0125),
                                  np.gradient(cols, 0.0125, axis=0, edge_order=2))
    reference = np.concatenate(([0.0], np.cumsum(0.0125 * (x[1:] + x[:-1]) / 2.0)))
    np.testing.assert_array_equal(cumulative_trapezoid(x, 0.0125), reference)
    phase = np.angle(np.exp(1j * np.cumsum(RNG.uniform(-4, 4, n))))
    phase[::5] = np.pi
    np.testing.assert_array_equal(unwrap(phase), np.unwrap(phase))
    assert first_nonfinite(x) == -1
    x[n // 2] = np.nan
    assert first_nonfinite(x) == n // 2


def test_criteria_kernels_equal_the_numpy_expressions_bit_for_bit():
    from scipy.integrate import trapezoid

    from criteria import kernels
    from criteria.finite_difference import DERIVATIVE_SCHEMES, time_derivative

    n = 3571
    f_V, f_S = np.vstack((np.zeros(n), _signal(n))), np.vstack((_signal(n), _signal(n)))
    k, sc, sh = kernels.cue_errors(f_V, f_S)
    den = np.abs(f_V).sum(axis=-1)
    k_ref = np.where(den > 0, np.abs(f_S).sum(axis=-1) / np.where(den > 0, den, 1.0), 0.0)
    np.testing.assert_array_equal(k, k_ref)
    np.testing.assert_array_equal(sc, f_V * (1.0 - k_ref[:, None]))
    np.testing.assert_array_equal(sh, k_ref[:, None] * f_V - f_S)
    omega_sum = np.vstack((_signal(n), _signal(n), _signal(n)))
    for code, scheme in enumerate(DERIVATIVE_SCHEMES):
        np.testing.assert_array_equal(kernels.rates(f_S, 0.0125, code), time_derivative(f_S, 0.0125, scheme))
        sums = kernels.good_levels(sc, sh, f_S, f_V, f_V, omega_sum, 0.0125, code)
        errors = np.stack((sc, sh, f_S, f_V))
        rates = time_derivative(errors.reshape(-1, n), 0.0125, scheme).reshape(errors.shape)
        np.testing.assert_array_equal(sums[:4], np.sqrt(np.sum(errors ** 2, axis=1)).sum(axis=-1) / (n - 1))
        np.testing.assert_array_equal(sums[4:8], np.sqrt(np.sum(rates ** 2, axis=1)).sum(axis=-1) / (n - 1))
        assert sums[11] == np.max(np.abs(time_derivative(omega_sum, 0.0125, scheme)))
        ms = kernels.error_mean_squares(f_S, f_V, 0.0125, code)
        assert ms[0] == np.mean(np.sum(f_S ** 2, axis=0))
        assert ms[3] == np.mean(np.sum(time_derivative(f_V, 0.0125, scheme) ** 2, axis=0))
    a, b = _signal(n), _signal(n)
    assert kernels.integral_ratio(a, b) == trapezoid(np.abs(a)) / trapezoid(np.abs(b))
    assert kernels.integral_ratio(a, np.zeros(n)) == 0.0
    pose = RNG.standard_normal((n, 6))
    lo, hi = kernels.pose_extremes(pose, a)
    np.testing.assert_array_equal(lo, [*pose.min(axis=0), a.min()])
    np.testing.assert_array_equal(hi, [*pose.max(axis=0), a.max()])


def test_filter_design_equals_numpy_polynomials_bit_for_bit():
    from mcas.blocks.filters import bilinear_polys, highpass_2nd_polys, highpass_3rd_polys

    def reference_bilinear(num, den, Ts):  # the numpy version this replaced
        num, den = np.trim_zeros(np.asarray(num, float), "f"), np.trim_zeros(np.asarray(den, float), "f")
        D = max(num.size, den.size) - 1
        z_minus, z_plus = np.poly1d([1.0, -1.0]), np.poly1d([1.0, 1.0])
        basis = [(2.0 / Ts) ** k * np.polymul(z_minus ** k, z_plus ** (D - k)).coeffs for k in range(D + 1)]

        def substitute(p):
            out = np.zeros(D + 1)
            for i, coef in enumerate(p):
                out += coef * basis[p.size - 1 - i]
            return out
        b, a = substitute(num), substitute(den)
        return b / a[0], a / a[0]

    for _ in range(200):
        w, z, wb = 10 ** RNG.uniform(-2, 1), RNG.uniform(0.1, 3), 10 ** RNG.uniform(-3, 1)
        num, den = highpass_2nd_polys(w, z)
        n3, d3 = highpass_3rd_polys(w, z, wb)
        np.testing.assert_array_equal(n3, np.polymul(num, [1.0, 0.0]))
        np.testing.assert_array_equal(d3, np.polymul(den, [1.0, wb]))
        for got, want in zip(bilinear_polys(n3, d3, 0.0125), reference_bilinear(n3, d3, 0.0125), strict=True):
            np.testing.assert_array_equal(got, want)


def test_solve_care_equals_scipy_bit_for_bit_and_fails_like_it():
    from scipy import linalg

    from mcas.algorithms import linear_optimal
    from mcas.algorithms.ops import STRUCTURE
    from mcas.blocks.riccati import solve_care
    from mcas.registry import get_mca

    prob = linear_optimal.design(STRUCTURE, get_mca("OpS").preset("default")).problem
    for scale in (1.0, 0.3, 7.0):
        args = (prob.A, prob.B, prob.R1 * scale, prob.R2, prob.R12 * np.sqrt(scale))
        np.testing.assert_array_equal(solve_care(*args), linalg.solve_continuous_are(*args[:4], s=args[4]))
    unstabilisable = (np.eye(2), np.zeros((2, 1)), np.eye(2), np.eye(1), np.zeros((2, 1)))
    with pytest.raises(linalg.LinAlgError) as ours:
        solve_care(*unstabilisable)
    with pytest.raises(linalg.LinAlgError) as theirs:
        linalg.solve_continuous_are(*unstabilisable[:4], s=unstabilisable[4])
    assert str(ours.value) == str(theirs.value)


def test_tustin_is_cont2discretes_bilinear_formula_to_rounding():
    from scipy import signal

    from mcas.blocks.state_space import tustin

    for _ in range(100):
        n, m, p = RNG.integers(1, 13), RNG.integers(1, 3), RNG.integers(1, 4)
        A = RNG.normal(size=(n, n)) * 10 ** RNG.uniform(-2, 2)
        B, C, D = RNG.normal(size=(n, m)), RNG.normal(size=(p, n)), RNG.normal(size=(p, m))
        want = signal.cont2discrete((A, B, C, D), 0.0125, method="bilinear")[:4]
        for got, ref in zip(tustin(A, B, C, D, 0.0125), want, strict=True):
            np.testing.assert_allclose(got, ref, rtol=0, atol=1e-14 * np.abs(ref).max())
    with pytest.raises(ValueError, match="singular"):
        tustin(np.eye(2) * 160.0, np.ones((2, 1)), np.ones((1, 2)), np.zeros((1, 1)), 0.0125)


def test_a_csv_ride_runs_on_the_kernels_compiled_for_built_in_tracks(tmp_path):
    """A CSV track's arrays have the layout of a built-in track's, so no kernel compiles again (a
    second specialisation would cost a fresh install seconds and skip numba's on-disk cache)."""
    import sys

    from numba.core.registry import CPUDispatcher

    import criteria
    from mcas.pipeline import simulate_ride
    from mcas.registry import get_mca
    from mcas.tracks import get_track, read_track_csv, write_track_csv

    def signatures() -> dict[str, int]:
        return {f"{mod}.{name}": len(obj.signatures) for mod, m in list(sys.modules.items())
                if mod.startswith(("mcas", "criteria")) for name, obj in vars(m).items()
                if isinstance(obj, CPUDispatcher)}

    built_in = get_track("lane-change")
    csv = read_track_csv(write_track_csv(built_in, tmp_path / "ride.csv"))
    profile = criteria.get_profile("default")
    for name in ("CLRN", "ADRN", "ZyRo", "OpTNon", "MPC"):
        spec = get_mca(name)
        p = spec.preset("default")
        criteria.evaluate(simulate_ride(spec, p, built_in, 0.4), profile)
        before = signatures()
        criteria.evaluate(simulate_ride(spec, p, csv, 0.4), profile)
        assert signatures() == before, name
