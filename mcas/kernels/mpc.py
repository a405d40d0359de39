"""The linear MPC's compiled arithmetic (thesis 4.6): the condensed prediction, its stacked signals
and their least-squares terms, the held-input transitions, the interior shortcut, and the MPC loop
between QP solves.

Products are summed in the index order of the contraction, each output entry on its own (the
loops over the contiguous output index vectorise); zero factors are skipped (exact: they add 0).

``segment`` runs MPC steps j0, j0+1, … while the unconstrained minimiser U₀ = K0·θ lies strictly
inside every bound (``interior_solution``) or the last QP's active set still gives the solution
(``held_active_set``), and returns the first step that needs the QP solver
(its θ left in ``theta``, the QP's data in the solver's buffers) or J when the ride is done.  The
caller solves that QP (DAQP), puts its input into ``u`` and resumes ``segment`` at that step with
``resume`` set.

θ layout: θ[:nx] = x (the recorded state), θ[nx] = the reference sample f_ref[j·ratio], then
the previous input u when ``with_u`` (MPC*).  The model step is x' = Ad·θ[:nd] + Bd·u
(nd = 8 for MPC*, nd = 5 for exMPCFK, whose reference is a constant state of its model).
"""

from __future__ import annotations

import numpy as np

from mcas.kernels import compiled


@compiled
def _add_product(out, a, X):
    """out[c] += Σ_k a[k]·X[k, c] (whole vectors and matrices: no views are made)."""
    for k in range(a.size):
        ak = a[k]
        if ak != 0.0:
            for c in range(out.size):
                out[c] += ak * X[k, c]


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
        j = min(i, Nc - 1)
        for r in range(n):
            for k in range(n):
                a = A[r, k]
                if a != 0.0:
                    for c in range(nU):
                        Xu[i + 1, r, c] += a * Xu[i, k, c]
                    for c in range(n):
                        Xt[i + 1, r, c] += a * Xt[i, k, c]
            for k in range(m):      # B·Uu[i]: input k is column j·m + k of U
                Xu[i + 1, r, j * m + k] += B[r, k]
    return Xu, Xt, Uu


@compiled
def stacked_signal(Xu, Xt, Uu, steps, Cx, Du, Et):
    """(M, L) of s_i = Cx·x_i + Du·u_i + Et·θ at i = steps[s], blocks (len(steps), rows, ·): M[s] =
    Cx·Xu[i] + Du·Uu[i], L[s] = Cx·Xt[i] + Et.  An absent term is a matrix with no columns."""
    S, rows = steps.size, Cx.shape[0]
    nU, nth = Xu.shape[2], Xt.shape[2]
    M = np.zeros((S, rows, nU))
    L = np.zeros((S, rows, nth))
    for s in range(S):
        i = steps[s]
        for r in range(rows):
            for k in range(Cx.shape[1]):
                a = Cx[r, k]
                if a != 0.0:
                    for c in range(nU):
                        M[s, r, c] += a * Xu[i, k, c]
                    for c in range(nth):
                        L[s, r, c] += a * Xt[i, k, c]
            for k in range(Du.shape[1]):    # Du·Uu[i]: Uu[i] selects one column of U per input
                for c in range(nU):
                    if Uu[i, k, c] != 0.0:
                        M[s, r, c] += Du[r, k]
            for c in range(Et.shape[1]):
                L[s, r, c] += Et[r, c]
    return M, L


@compiled
def add_gram(M, L, w, H, F):
    """H += 2·Mᵀ·diag(w)·M and F += 2·Mᵀ·diag(w)·L (a weighted least-squares term's Hessian and
    linear-term matrix), each entry summed over the rows in order."""
    rows, nU = M.shape
    nth = L.shape[1]
    h = np.zeros((nU, nU))
    f = np.zeros((nU, nth))
    for r in range(rows):
        wr = w[r]
        for a in range(nU):
            ma = M[r, a]
            if ma != 0.0:
                for b in range(nU):
                    h[a, b] += ma * (wr * M[r, b])
                for b in range(nth):
                    f[a, b] += ma * (wr * L[r, b])
    for a in range(nU):
        for b in range(nU):
            H[a, b] += 2.0 * h[a, b]
        for b in range(nth):
            F[a, b] += 2.0 * f[a, b]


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
            for k in range(n):
                a = Phi1[r, k]
                if a != 0.0:
                    for c in range(n):
                        Phi[m, r, c] += a * Phi[m - 1, k, c]
                    for c in range(nu):
                        Gam[m, r, c] += a * Gam[m - 1, k, c]
            for c in range(nu):
                Gam[m, r, c] += Gam1[r, c]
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
    s[:] = 0.0
    _add_product(s, theta, GT)
    for r in range(s.size):
        if not (lo[r] + margin < s[r] < hi[r] - margin):
            return False
    return True


@compiled
def active_law(Hinv, A, lam, S, mask, Winv, Z, PT):
    """The law of the QP's active set, kept for the next steps: the rows S with a multiplier
    (``lam`` from DAQP, > 0 at the upper bound: ``mask`` = +1, < 0 at the lower: −1), W = A_S·H⁻¹·A_Sᵀ
    inverted into ``Winv``, Z = H⁻¹·A_Sᵀ·W⁻¹ and Pᵀ = (A·Z)ᵀ.  Returns |S|, 0 when there is none
    or W is singular (linearly dependent active rows)."""
    rows, nU = A.shape
    nS = 0
    for r in range(rows):
        mask[r] = 0
    for r in range(rows):
        if lam[r] != 0.0:
            if nS == nU:
                mask[:] = 0
                return 0
            S[nS] = r
            mask[r] = 1 if lam[r] > 0.0 else -1
            nS += 1
    if nS == 0:
        return 0
    HA = np.zeros((nU, nS))                 # H⁻¹·A_Sᵀ
    for a in range(nU):
        for i in range(nS):
            for b in range(nU):
                HA[a, i] += Hinv[a, b] * A[S[i], b]
    W = np.zeros((nS, 2 * nS))              # [W | I] → [I | W⁻¹] (Gauss-Jordan, partial pivoting)
    for i in range(nS):
        for k in range(nS):
            for b in range(nU):
                W[i, k] += A[S[i], b] * HA[b, k]
        W[i, nS + i] = 1.0
    scale = 0.0
    for i in range(nS):
        scale = max(scale, abs(W[i, i]))
    for c in range(nS):
        piv = c
        for i in range(c + 1, nS):
            if abs(W[i, c]) > abs(W[piv, c]):
                piv = i
        if not abs(W[piv, c]) > 1e-12 * scale:
            mask[:] = 0
            return 0
        for k in range(2 * nS):
            W[c, k], W[piv, k] = W[piv, k], W[c, k]
        inv = 1.0 / W[c, c]
        for k in range(2 * nS):
            W[c, k] *= inv
        for i in range(nS):
            if i != c and W[i, c] != 0.0:
                w = W[i, c]
                for k in range(2 * nS):
                    W[i, k] -= w * W[c, k]
    for i in range(nS):
        for k in range(nS):
            Winv[i, k] = W[i, nS + k]
    for a in range(nU):
        for k in range(nS):
            acc = 0.0
            for i in range(nS):
                acc += HA[a, i] * Winv[i, k]
            Z[a, k] = acc
    for k in range(nS):
        for r in range(rows):
            acc = 0.0
            for a in range(nU):
                acc += A[r, a] * Z[a, k]
            PT[k, r] = acc
    return nS


@compiled
def held_active_set(nS, S, mask, Winv, Z, PT, lo, hi, t, margin, U, d):
    """The QP's solution when the active set S of ``active_law`` still holds at θ (``t`` = G·θ and
    ``U`` = U₀ from ``interior_solution``): the equality-constrained minimiser U = U₀ − Z·d with
    d = G_S·θ − b_S, provided every multiplier λ = W⁻¹·d keeps its sign by ``margin`` and every
    other row is strictly inside its bounds (the KKT conditions: then it is the unique solution).
    U is updated only when True."""
    if nS == 0:
        return False
    for i in range(nS):
        r = S[i]
        d[i] = t[r] - (hi[r] if mask[r] > 0 else lo[r])
    for i in range(nS):
        lam = 0.0
        for k in range(nS):
            lam += Winv[i, k] * d[k]
        if not (mask[S[i]] * lam > margin):
            return False
    for r in range(t.size):
        if mask[r] == 0:
            v = t[r]
            for i in range(nS):
                v -= PT[i, r] * d[i]
            if not (lo[r] + margin < v < hi[r] - margin):
                return False
    for a in range(U.size):
        acc = 0.0
        for i in range(nS):
            acc += Z[a, i] * d[i]
        U[a] -= acc
    return True


@compiled
def qp_vectors(FT, LT, lo, hi, theta, f, blower, bupper):
    """The QP's data at θ: f = F·θ and the bounds lo − L·θ, hi − L·θ (``FT``, ``LT`` = Fᵀ, Lᵀ)."""
    f[:] = 0.0
    _add_product(f, theta, FT)
    blower[:] = 0.0
    _add_product(blower, theta, LT)
    for r in range(lo.size):
        shift = blower[r]
        blower[r] = lo[r] - shift
        bupper[r] = hi[r] - shift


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
def segment(j0, J, resume, ratio, f_ref, x, u, theta, nx, with_u, Ad, Bd, K0, GT, lo, hi, margin, U,
            nS, S, mask, Winv, Z, PT, FT, LT, f, blower, bupper, xs, us):
    """MPC steps from j0 while no bound is near or the last QP's active set holds (``nS[0]`` rows,
    ``held_active_set``; state ``x`` and input ``u`` updated in place); with ``resume`` step j0
    takes the input already in ``u`` (the QP's) and θ as left.  At the step returned (< J) the
    QP's data at θ are left in f, blower, bupper (``qp_vectors``)."""
    x_next = np.empty(Ad.shape[0])
    s = np.empty(GT.shape[1])
    d = np.empty(U.size)
    for j in range(j0, J):
        if not (resume and j == j0):
            for i in range(nx):
                theta[i] = x[i]
            theta[nx] = f_ref[j * ratio]
            if with_u:
                for i in range(u.size):
                    theta[nx + 1 + i] = u[i]
            if not (interior_solution(K0, GT, lo, hi, theta, margin, U, s)
                    or held_active_set(nS[0], S, mask, Winv, Z, PT, lo, hi, s, margin, U, d)):
                qp_vectors(FT, LT, lo, hi, theta, f, blower, bupper)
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
    m = k % ratio (k < n), the state and input of MPC step j held over its ``ratio`` samples.

    The ``ratio`` samples of step j are one block of ratio·nx values, P·x_j + Q·u_j with
    P[c, m·nx + i] = Φ[m, i, c] (Q likewise from Γ): long contiguous loops."""
    nx, nu = Phi.shape[1], Gam.shape[2]
    w = ratio * nx
    P = np.empty((nx, w))
    Q = np.empty((nu, w))
    for m in range(ratio):
        for i in range(nx):
            for c in range(nx):
                P[c, m * nx + i] = Phi[m, i, c]
            for c in range(nu):
                Q[c, m * nx + i] = Gam[m, i, c]
    out = np.zeros(n * nx)
    g = np.empty(w)
    for j in range(xs.shape[0]):
        base = j * w
        size = min(w, n * nx - base)
        for c in range(nx):
            a = xs[j, c]
            for t in range(size):
                out[base + t] += a * P[c, t]
        for t in range(size):
            g[t] = 0.0
        for c in range(nu):
            a = us[j, c]
            for t in range(size):
                g[t] += a * Q[c, t]
        for t in range(size):
            out[base + t] += g[t]
    return out.reshape(n, nx)
