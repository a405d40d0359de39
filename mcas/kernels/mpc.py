"""The linear MPC's compiled arithmetic (thesis 4.6): the condensed prediction, the held-input
transitions, the interior shortcut, and the MPC loop between QP solves.

``segment`` runs MPC steps j0, j0+1, … while the unconstrained minimiser U₀ = K0·θ lies strictly
inside every bound (``interior_solution``), and returns the first step that needs the QP solver
(its θ left in ``theta``) or J when the ride is done.  The caller solves that QP (DAQP), puts
its input into ``u`` and resumes ``segment`` at that step with ``resume`` set.

θ layout: θ[:nx] = x (the recorded state), θ[nx] = the reference sample f_ref[j·ratio], then
the previous input u when ``with_u`` (MPC*).  The model step is x' = Ad·θ[:nd] + Bd·u
(nd = 8 for MPC*, nd = 5 for exMPCFK, whose reference is a constant state of its model).
"""

from __future__ import annotations

import numpy as np

from mcas.kernels import compiled


@compiled
def condense(A, B, N, Nc, n_theta):
    """The condensed prediction x_i = Xu[i]·U + Xt[i]·θ, u_i = Uu[i]·U (i = 0..N) of
    x_{i+1} = A x_i + B u_i with u_i = u_{Nc−1} for i ≥ Nc and x_0 = θ[:n]; returns (Xu, Xt, Uu)."""
    n, m = B.shape
    nU = m * Nc
    Uu = np.zeros((N, m, nU))
    for i in range(N):
        j = min(i, Nc - 1)
        for r in range(m):
            Uu[i, r, j * m + r] = 1.0
    Xu = np.zeros((N + 1, n, nU))
    Xt = np.zeros((N + 1, n, n_theta))
    for r in range(n):
        Xt[0, r, r] = 1.0
    for i in range(N):
        for r in range(n):
            for c in range(nU):
                acc = 0.0
                for k in range(n):
                    acc += A[r, k] * Xu[i, k, c]
                acc2 = 0.0
                for k in range(m):
                    acc2 += B[r, k] * Uu[i, k, c]
                Xu[i + 1, r, c] = acc + acc2
            for c in range(n):
                acc = 0.0
                for k in range(n):
                    acc += A[r, k] * Xt[i, k, c]
                Xt[i + 1, r, c] = acc
    return Xu, Xt, Uu


@compiled
def held_powers(Phi1, Gam1, count):
    """(Φ_m, Γ_m), m = 0..count−1, of the one-sample pair (Φ_1, Γ_1) of a held input:
    Φ_{m+1} = Φ_1·Φ_m, Γ_{m+1} = Φ_1·Γ_m + Γ_1 (Φ_0 = I, Γ_0 = 0)."""
    n, nu = Gam1.shape
    Phi = np.zeros((count, n, n))
    Gam = np.zeros((count, n, nu))
    for r in range(n):
        Phi[0, r, r] = 1.0
    for m in range(1, count):
        for r in range(n):
            for c in range(n):
                acc = 0.0
                for k in range(n):
                    acc += Phi1[r, k] * Phi[m - 1, k, c]
                Phi[m, r, c] = acc
            for c in range(nu):
                acc = 0.0
                for k in range(n):
                    acc += Phi1[r, k] * Gam[m - 1, k, c]
                Gam[m, r, c] = acc + Gam1[r, c]
    return Phi, Gam


@compiled
def interior_solution(K0, GT, lo, hi, theta, margin, U, s):
    """U = K0·θ (the unconstrained minimiser); True when lo + margin < G·θ < hi − margin, G = A·K0 + L
    the constraint rows at U₀ (``GT`` = Gᵀ, ``s`` scratch of one entry per row)."""
    nU, nth = K0.shape
    for i in range(nU):
        acc = 0.0
        for j in range(nth):
            acc += K0[i, j] * theta[j]
        U[i] = acc
    rows = GT.shape[1]
    for r in range(rows):
        s[r] = GT[0, r] * theta[0]
    for j in range(1, nth):
        t = theta[j]
        for r in range(rows):
            s[r] += GT[j, r] * t
    for r in range(rows):
        if not (lo[r] + margin < s[r] < hi[r] - margin):
            return False
    return True


@compiled
def qp_vectors(F, L, lo, hi, theta, f, blower, bupper):
    """The QP's data at θ: f = F·θ and the bounds lo − L·θ, hi − L·θ."""
    nth = theta.size
    for i in range(F.shape[0]):
        acc = 0.0
        for j in range(nth):
            acc += F[i, j] * theta[j]
        f[i] = acc
    for r in range(L.shape[0]):
        acc = 0.0
        for j in range(nth):
            acc += L[r, j] * theta[j]
        blower[r] = lo[r] - acc
        bupper[r] = hi[r] - acc


@compiled
def advance(theta, u, Ad, Bd, nx, j, xs, us, x_next):
    """Record x = θ[:nx] and u at step j, and put Ad·θ[:nd] + Bd·u into ``x_next``."""
    nd = Ad.shape[1]
    for i in range(nx):
        xs[j, i] = theta[i]
    for i in range(u.size):
        us[j, i] = u[i]
    for r in range(Ad.shape[0]):
        acc = 0.0
        for c in range(nd):
            acc += Ad[r, c] * theta[c]
        for c in range(u.size):
            acc += Bd[r, c] * u[c]
        x_next[r] = acc


@compiled
def segment(j0, J, resume, ratio, f_ref, x, u, theta, nx, with_u, Ad, Bd, K0, GT, lo, hi, margin, U, xs, us):
    """MPC steps from j0 while no bound is near (state ``x`` and input ``u`` updated in place);
    with ``resume`` step j0 takes the input already in ``u`` (the QP's) and θ as left."""
    x_next = np.empty(Ad.shape[0])
    s = np.empty(GT.shape[1])
    for j in range(j0, J):
        if not (resume and j == j0):
            for i in range(nx):
                theta[i] = x[i]
            theta[nx] = f_ref[j * ratio]
            if with_u:
                for i in range(u.size):
                    theta[nx + 1 + i] = u[i]
            if not interior_solution(K0, GT, lo, hi, theta, margin, U, s):
                return j
            for i in range(u.size):
                u[i] = U[i]
        advance(theta, u, Ad, Bd, nx, j, xs, us, x_next)
        for i in range(x_next.size):
            x[i] = x_next[i]
    return J


@compiled
def zoh_trajectory(Phi, Gam, xs, us, ratio, n):
    """The exact ZOH trajectory on the track grid: x(k) = Φ[m]·x_j + Γ[m]·u_j, j = k // ratio,
    m = k % ratio (k < n), the state and input of MPC step j held over its ``ratio`` samples."""
    nx, nu = Phi.shape[1], Gam.shape[2]
    out = np.empty((n, nx))
    for k in range(n):
        j, m = k // ratio, k % ratio
        for i in range(nx):
            acc = 0.0
            for c in range(nx):
                acc += Phi[m, i, c] * xs[j, c]
            acc2 = 0.0
            for c in range(nu):
                acc2 += Gam[m, i, c] * us[j, c]
            out[k, i] = acc + acc2
    return out
