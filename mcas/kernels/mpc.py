"""The MPC loop between QP solves (thesis 4.6): θ, the interior shortcut, the model step.

``segment`` runs MPC steps j0, j0+1, … while the unconstrained minimiser U₀ = K0·θ lies strictly
inside every bound (``mcas.blocks.linear_mpc.interior_solution``), and returns the first step that
needs the QP solver (its θ left in ``theta``) or J when the ride is done.  The caller solves that
QP (DAQP) and calls ``advance`` with its input.

θ layout: θ[:nx] = x (the recorded state), θ[nx] = the reference sample f_ref[j·ratio], then
the previous input u when ``with_u`` (MPC*).  The model step is x' = Ad·θ[:nd] + Bd·u
(nd = 8 for MPC*, nd = 5 for exMPCFK, whose reference is a constant state of its model).
"""

from __future__ import annotations

import numpy as np

from mcas.blocks.linear_mpc import interior_solution
from mcas.kernels import compiled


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
def segment(j0, J, ratio, f_ref, x, u, theta, nx, with_u, Ad, Bd, K0, A, L, lo, hi, margin, U, xs, us):
    """MPC steps from j0 while no bound is near (state ``x`` and input ``u`` updated in place)."""
    x_next = np.empty(Ad.shape[0])
    for j in range(j0, J):
        for i in range(nx):
            theta[i] = x[i]
        theta[nx] = f_ref[j * ratio]
        if with_u:
            for i in range(u.size):
                theta[nx + 1 + i] = u[i]
        if not interior_solution(K0, A, L, lo, hi, theta, margin, U):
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
