"""numpy's sums, differences and integrals on 1-D arrays as compiled loops, bit for bit.

The plant and the criteria apply a few dozen numpy functions to 3571-sample arrays per
evaluation; at ~5–20 µs of call overhead each that was most of their time.  These kernels do
the same arithmetic in the same order as numpy 2.x, so a compiled function that fuses a chain of
them returns the same bits (``tests/test_kernels.py`` compares every one with numpy):

* ``pairwise_sum`` — ``numpy.add.reduce`` on a contiguous array: pairwise summation in blocks
  of at most 128 with 8 accumulators (``np.sum``, ``np.mean``'s numerator, ``trapezoid``);
* ``gradient`` — ``numpy.gradient(f, h, edge_order=1|2)`` on a uniform grid;
* ``cumulative_trapezoid`` — ∫f from 0 by the trapezoidal rule, a sequential ``cumsum``;
* ``unwrap`` — ``numpy.unwrap`` with period 2π;
* ``first_nonfinite`` — the index ``np.flatnonzero(~np.isfinite(a))[0]`` (−1 if none).
"""

from __future__ import annotations

import math

import numpy as np

from mcas.kernels import compiled

PAIRWISE_BLOCK = 128
"""numpy's ``PW_BLOCKSIZE``: below it a block is summed with 8 interleaved accumulators."""


@compiled
def _block_sum(a, lo, n):
    """numpy's leaf of the pairwise sum: Σ a[lo:lo+n], n ≤ 128, with 8 interleaved accumulators."""
    if n < 8:
        res = 0.0
        for i in range(lo, lo + n):
            res += a[i]
        return res
    r0, r1, r2, r3 = a[lo], a[lo + 1], a[lo + 2], a[lo + 3]
    r4, r5, r6, r7 = a[lo + 4], a[lo + 5], a[lo + 6], a[lo + 7]
    i = 8
    stop = n - n % 8
    while i < stop:
        j = lo + i
        r0 += a[j]
        r1 += a[j + 1]
        r2 += a[j + 2]
        r3 += a[j + 3]
        r4 += a[j + 4]
        r5 += a[j + 5]
        r6 += a[j + 6]
        r7 += a[j + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += a[lo + i]
        i += 1
    return res


@compiled
def pairwise_sum(a, lo, n):
    """Σ a[lo:lo+n] in numpy's pairwise order (``umath/loops_utils.h``: ``pairwise_sum``).

    numpy recurses: a block of more than 128 is split at n2 = n/2 rounded down to a multiple of 8
    and the two halves' sums are added.  The same tree is walked here with an explicit stack
    (numba cannot cache a recursive function that other kernels call).
    """
    if n <= PAIRWISE_BLOCK:
        return _block_sum(a, lo, n)
    depth = 64
    los = np.empty(depth, np.int64)
    ns = np.empty(depth, np.int64)
    stage = np.empty(depth, np.int64)
    vals = np.empty(depth)
    los[0], ns[0], stage[0] = lo, n, 0
    sp, vp = 1, 0
    while sp > 0:
        top = sp - 1
        lo_, n_ = los[top], ns[top]
        if n_ <= PAIRWISE_BLOCK:
            vals[vp] = _block_sum(a, lo_, n_)
            vp += 1
            sp -= 1
            continue
        n2 = n_ // 2
        n2 -= n2 % 8
        if stage[top] == 0:
            stage[top] = 1
            los[sp], ns[sp], stage[sp] = lo_, n2, 0
            sp += 1
        elif stage[top] == 1:
            stage[top] = 2
            los[sp], ns[sp], stage[sp] = lo_ + n2, n_ - n2, 0
            sp += 1
        else:
            vals[vp - 2] = vals[vp - 2] + vals[vp - 1]
            vp -= 1
            sp -= 1
    return vals[0]


@compiled
def total(a):
    """``np.sum(a)`` of a contiguous 1-D array."""
    return pairwise_sum(a, 0, a.size)


@compiled
def gradient_into(f, h, edge_order, out):
    """``out[:] = numpy.gradient(f, h, edge_order=edge_order)`` for a 1-D ``f`` (at least 3 samples)."""
    n = f.size
    two_h = 2.0 * h
    for k in range(1, n - 1):
        out[k] = (f[k + 1] - f[k - 1]) / two_h
    if edge_order == 1:
        out[0] = (f[1] - f[0]) / h
        out[n - 1] = (f[n - 1] - f[n - 2]) / h
    else:
        out[0] = (-1.5 / h) * f[0] + (2.0 / h) * f[1] + (-0.5 / h) * f[2]
        out[n - 1] = (0.5 / h) * f[n - 3] + (-2.0 / h) * f[n - 2] + (1.5 / h) * f[n - 1]


@compiled
def gradient(f, h):
    """``numpy.gradient(f, h, edge_order=2)`` of a 1-D array."""
    out = np.empty(f.size)
    gradient_into(f, h, 2, out)
    return out


@compiled
def gradient_columns(f, h):
    """``numpy.gradient(f, h, axis=0, edge_order=2)`` of an (n, m) array."""
    out = np.empty(f.shape)
    col = np.empty(f.shape[0])
    res = np.empty(f.shape[0])
    for j in range(f.shape[1]):
        for k in range(f.shape[0]):
            col[k] = f[k, j]
        gradient_into(col, h, 2, res)
        for k in range(f.shape[0]):
            out[k, j] = res[k]
    return out


@compiled
def cumulative_trapezoid(y, d):
    """∫y from 0 with the uniform step ``d``: ``[0, cumsum(d * (y[1:] + y[:-1]) / 2)]``."""
    n = y.size
    out = np.empty(n)
    out[0] = 0.0
    acc = 0.0
    for k in range(1, n):
        acc += d * (y[k] + y[k - 1]) / 2.0
        out[k] = acc
    return out


@compiled
def unwrap(p):
    """``numpy.unwrap(p)`` (period 2π, discontinuity π) of a 1-D array."""
    n = p.size
    out = np.empty(n)
    out[0] = p[0]
    two_pi = 2.0 * math.pi
    correction = 0.0
    for k in range(1, n):
        dd = p[k] - p[k - 1]
        if abs(dd) >= math.pi:  # numpy's correction, zero below the discontinuity π
            ddmod = np.mod(dd + math.pi, two_pi) - math.pi
            if ddmod == -math.pi and dd > 0.0:
                ddmod = math.pi
            correction += ddmod - dd
        out[k] = p[k] + correction
    return out


@compiled
def first_nonfinite(a):
    """Index of the first non-finite sample of a 1-D array, or −1."""
    for k in range(a.size):
        if not math.isfinite(a[k]):
            return k
    return -1
