"""Optimal washout design: augmented system, Riccati solution, washout filters W(s) (thesis 4.3).

The problem (eq. 4.20-4.23): the vehicle input u_V is filtered white noise
ẋ_n = A_n x_n + B_n n, u_V = C_n x_n with A_n = diag(−γ), B_n = diag(γ), C_n = I (eq. 4.20);
the augmented plant ẋ = A x + B u_S + H n, y = C x + D u_S with y = [e; x_c] (e the vestibular
sensation error, x_c the simulator states) and the cost E∫(eᵀQe + u_SᵀRu_S + x_cᵀR_c x_c)dt
(eq. 4.22), i.e. the weight G = diag(Q, R_c) on y (eq. 4.52).

Two thesis layouts of the augmented state are built:

* ``sivan_problem`` (eq. 4.28-4.30, OpS, OpRN): x = [x_V, x_S, x_n], vehicle and simulator
  vestibular states separately, x_S = [vestibular, x_c];
* ``telban_problem`` (eq. 4.50-4.51, OpT, OpTYM): x = [x_e, x_c, x_n] with the error states
  x_e = x_S − x_V.

``solve_washout`` solves eq. 4.32-4.33 (cross term R12 = CᵀGD) with
scipy's ``solve_continuous_are`` algorithm (``solve_care``) and returns u_S = −F x and the washout filters
W(s): u_V → u_S.  With C_n = I the noise states *are* u_V, so W is the closed loop of the other
states with x_n replaced by the input u_V — a state-space realisation of eq. 4.34 / 4.53 built
without any polynomial expansion:

    ẋ_p = (A_pp − B_p F_p) x_p + (A_pn − B_p F_n) u_V,   u_S = −F_p x_p − F_n u_V.

Decision (documented): in the Sivan layout the vehicle's own x_c states of eq. 4.26 are left out.
They enter neither the cost nor any other state (C̄ = [C̃, 0], eq. 4.28), so their feedback gain
is zero; kept, they would be uncontrollable and (with 0* > 0) unstable, and the CARE would have
no stabilising solution.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache, cached_property
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from scipy import linalg
from scipy.linalg.lapack import get_lapack_funcs

from mcas.errors import McatuneError

if TYPE_CHECKING:  # python-control is imported where it is used: ~1 s a process that needs none
    import control

ZERO_STAR = 1e-5
"""0* of Sivan et al. (1982): the diagonal of the simulator-state integrators A_c (eq. 4.29)."""

SIMULATOR_STATES = ("iiint_a", "iint_a", "int_a", "phi")
"""Names of the possible simulator states x_c (Tab. B.3): ∫S_y, S_y, v_Sy, φ_S."""


class WashoutDesignError(McatuneError):
    """An optimal washout problem without a solution; the message names the cause."""


def simulator_states(names: Sequence[str], inputs: Sequence[str], zero_star: float = ZERO_STAR
                     ) -> tuple[np.ndarray, np.ndarray]:
    """(A_c, B_c) of the simulator states x_c (eq. 4.29, 4.36; Tab. B.3).

    Integrator chain ∭a → ∬a → ∫a ← a_Sy and φ_S ← φ̇_S, each with 0* on the diagonal.
    ``inputs`` are the names of u_S (``a_y``, ``phi``, ``phi_dot``).  Eq. 4.36 prints the a_Sy
    column of B_c in the place of u1 although OpRN's u1 is φ_S: B_c is built from the names.
    """
    names, inputs = list(names), list(inputs)
    bad = [nm for nm in names if nm not in SIMULATOR_STATES]
    if bad:
        raise WashoutDesignError(f"unknown state(s) {names(bad)}; "
                                 f"known: {names(SIMULATOR_STATES)}", field="simulator_states")
    n, m = len(names), len(inputs)
    A = zero_star * np.eye(n)
    B = np.zeros((n, m))
    idx = {nm: i for i, nm in enumerate(names)}
    feeds = {"iiint_a": "iint_a", "iint_a": "int_a"}
    for nm, i in idx.items():
        if nm in feeds:
            if feeds[nm] not in idx:
                raise WashoutDesignError(f"{nm} needs {feeds[nm]} in x_c", field="simulator_states")
            A[i, idx[feeds[nm]]] = 1.0
        elif nm == "int_a":
            B[i, inputs.index("a_y")] = 1.0
        elif nm == "phi":
            if "phi_dot" not in inputs:
                raise WashoutDesignError("phi as a state needs phi_dot as an input", field="simulator_states")
            B[i, inputs.index("phi_dot")] = 1.0
    return A, B


def noise_model(gammas: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
    """(A_n, B_n) = (diag(−γ), diag(γ)) of the filtered white noise (eq. 4.20), C_n = I."""
    g = np.asarray(gammas, dtype=float)
    for i, v in enumerate(g):
        if not (np.isfinite(v) and v > 0):
            raise WashoutDesignError(f"noise model: gamma{i + 1} must be > 0, got {v!r}")
    return -np.diag(g), np.diag(g)


@dataclass(frozen=True, eq=False)
class WashoutProblem:
    """Augmented system of eq. 4.21 and the weights of eq. 4.22/4.52.

    x = [x_p, x_n] with x_n = u_V (the last ``n_noise`` states); ``xc_slice`` locates x_c in x.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    H: np.ndarray
    G: np.ndarray
    R: np.ndarray
    n_noise: int
    xc_slice: slice
    layout: str
    input_names: tuple[str, ...]

    @cached_property
    def R1(self) -> np.ndarray:
        R1 = self.C.T @ self.G @ self.C
        return 0.5 * (R1 + R1.T)

    @cached_property
    def R12(self) -> np.ndarray:
        return self.C.T @ self.G @ self.D

    @cached_property
    def R2(self) -> np.ndarray:
        R2 = self.R + self.D.T @ self.G @ self.D
        return 0.5 * (R2 + R2.T)


def _weights(q: Sequence[float], r: Sequence[float], rc: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
    for label, vals, strict in (("q", q, False), ("r", r, True), ("rc", rc, False)):
        for i, v in enumerate(vals):
            if not np.isfinite(v) or v < 0 or (strict and v == 0):
                raise WashoutDesignError(f"{label}{i + 1} must be {'> 0' if strict else '≥ 0'}, "
                                         f"got {v!r}", field="weights")
    Gw = np.diag(np.concatenate((np.asarray(q, float), np.asarray(rc, float))))
    return Gw, np.diag(np.asarray(r, float))


def _vestibular_and_noise(vest: control.StateSpace, gammas: Sequence[float]) -> tuple[np.ndarray, ...]:
    """The vestibular model's A, B, C, D as float arrays, then the noise model's A_n, B_n (eq. 4.20)."""
    At, Bt, Ct, Dt = (np.asarray(M, float) for M in (vest.A, vest.B, vest.C, vest.D))
    return (At, Bt, Ct, Dt, *noise_model(gammas))


def sivan_problem(vest: control.StateSpace, A_c: np.ndarray, B_c: np.ndarray, gammas: Sequence[float],
                  q: Sequence[float], r: Sequence[float], rc: Sequence[float]) -> WashoutProblem:
    """Eq. 4.28-4.30: x = [x_V (vestibular), x_S = [vestibular, x_c], x_n].

    e = C̃x_S + D̃u_S − C̃x_V − D̃u_V (the negative of eq. 4.23: the cost is quadratic).
    """
    At, Bt, Ct, Dt, An, Bn = _vestibular_and_noise(vest, gammas)
    (nv, m), p, nc, nn = Bt.shape, Ct.shape[0], A_c.shape[0], An.shape[0]
    n = nv + (nv + nc) + nn
    A = np.zeros((n, n))
    A[:nv, :nv] = At
    A[:nv, -nn:] = Bt                     # vehicle vestibular driven by u_V = x_n
    A[nv:2 * nv, nv:2 * nv] = At          # Ā = diag(Ã, A_c)
    A[2 * nv:2 * nv + nc, 2 * nv:2 * nv + nc] = A_c
    A[-nn:, -nn:] = An
    B = np.zeros((n, m))
    B[nv:2 * nv] = Bt                     # B̄ = [B̃; B_c]
    B[2 * nv:2 * nv + nc] = B_c
    H = np.zeros((n, nn))
    H[-nn:] = Bn
    C = np.zeros((p + nc, n))
    C[:p, :nv] = -Ct
    C[:p, nv:2 * nv] = Ct
    C[:p, -nn:] = -Dt
    C[p:, 2 * nv:2 * nv + nc] = np.eye(nc)
    D = np.vstack((Dt, np.zeros((nc, m))))
    Gw, R = _weights(q, r, rc)
    return WashoutProblem(A=A, B=B, C=C, D=D, H=H, G=Gw, R=R, n_noise=nn,
                          xc_slice=slice(2 * nv, 2 * nv + nc), layout="sivan",
                          input_names=tuple(vest.input_labels))


def telban_problem(vest: control.StateSpace, A_c: np.ndarray, B_c: np.ndarray, gammas: Sequence[float],
                   q: Sequence[float], r: Sequence[float], rc: Sequence[float]) -> WashoutProblem:
    """Eq. 4.51: x = [x_e = x_S − x_V, x_c, x_n]; e = C̃x_e + D̃(u_S − u_V)."""
    At, Bt, Ct, Dt, An, Bn = _vestibular_and_noise(vest, gammas)
    (ne, m), p, nc, nn = Bt.shape, Ct.shape[0], A_c.shape[0], An.shape[0]
    n = ne + nc + nn
    A = np.zeros((n, n))
    A[:ne, :ne] = At
    A[ne:ne + nc, ne:ne + nc] = A_c
    A[-nn:, -nn:] = An
    A[:ne, -nn:] = -Bt
    B = np.zeros((n, m))
    B[:ne] = Bt
    B[ne:ne + nc] = B_c
    H = np.zeros((n, nn))
    H[-nn:] = Bn
    C = np.zeros((p + nc, ne + nc + nn))
    C[:p, :ne] = Ct
    C[:p, -nn:] = -Dt
    C[p:, ne:ne + nc] = np.eye(nc)
    D = np.vstack((Dt, np.zeros((nc, m))))
    Gw, R = _weights(q, r, rc)
    return WashoutProblem(A=A, B=B, C=C, D=D, H=H, G=Gw, R=R, n_noise=nn, xc_slice=slice(ne, ne + nc),
                          layout="telban", input_names=tuple(vest.input_labels))


class StateMatrices(NamedTuple):
    """(A, B, C, D) of a continuous state-space system, without a python-control object."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray


@dataclass(frozen=True, eq=False)
class WashoutSolution:
    """u_S = −F x (eq. 4.31), P of eq. 4.33 and the washout filters.

    ``W``: u_V → u_S (eq. 4.34 / 4.53); ``W_xc``: u_V → x_c (e.g. φ_S of OpT), same states.
    Both are python-control systems built on first use (an evaluation only needs the
    matrices of W, ``W_matrices``: building the two systems was ~0.3 ms of every OpS design).
    """

    problem: WashoutProblem
    F: np.ndarray
    P: np.ndarray
    W_matrices: StateMatrices
    Sel: np.ndarray
    """Rows selecting x_c from the closed-loop states x_p."""

    @cached_property
    def W(self) -> control.StateSpace:
        import control

        names = list(self.problem.input_names)
        return control.ss(*self.W_matrices, inputs=[f"{nm}_V" for nm in names],
                          outputs=[f"{nm}_S" for nm in names])

    @cached_property
    def W_xc(self) -> control.StateSpace:
        import control

        A, B = self.W_matrices.A, self.W_matrices.B
        return control.ss(A, B, self.Sel, np.zeros((self.Sel.shape[0], B.shape[1])),
                          inputs=[f"{nm}_V" for nm in self.problem.input_names])

    @property
    def F_p(self) -> np.ndarray:
        return self.F[:, :-self.problem.n_noise]

    @property
    def F_n(self) -> np.ndarray:
        """F3: the gain on the noise states x_n = u_V."""
        return self.F[:, -self.problem.n_noise:]

    @property
    def closed_loop_poles(self) -> np.ndarray:
        return np.linalg.eigvals(self.W_matrices.A)


@cache
def _lapack() -> tuple:
    """The double-precision LAPACK routines of ``solve_continuous_are`` and of the final solve."""
    return get_lapack_funcs(("gesdd", "gebal", "geqrf", "orgqr", "gges", "tgsen", "getrf", "gecon", "getrs"),
                            (np.empty((2, 2)),))


@cache
def _workspace(n: int, m: int) -> tuple[int, int, int]:
    """Optimal ``lwork`` of geqrf, orgqr and gges for n states and m inputs (queried once per shape)."""
    _, _, geqrf, orgqr, gges, *_ = _lapack()
    size = 2 * n + m
    qr = geqrf(np.zeros((size, m)), lwork=-1)
    ort = orgqr(np.zeros((size, size)), np.zeros(m), lwork=-1)
    qz = gges(_no_sort, np.zeros((2 * n, 2 * n)), np.zeros((2 * n, 2 * n)), jobvsl=0, lwork=-1)
    return tuple(int(res[-2][0].real) for res in (qr, ort, qz))


def _norm1(M: np.ndarray) -> float:
    """‖M‖₁, the largest column sum (``np.linalg.norm(M, 1)``)."""
    return float(np.abs(M).sum(axis=0).max())


def solve_care(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray, s: np.ndarray) -> np.ndarray:
    """The stabilising P of AᵀP + PA − (PB + S)R⁻¹(BᵀP + Sᵀ) + Q = 0 (eq. 4.33, real matrices).

    ``scipy.linalg.solve_continuous_are(a, b, q, r, s=s)`` step for step — the extended Hamiltonian
    pencil of Arnold & Laub with Benner's symplectic balancing, its deflation by a QR of the last n
    columns, the QZ decomposition ordered to the left half plane (gges, tgsen) and P = U₁₀U₀₀⁻¹ —
    with the LAPACK routines called directly, so P is the same bits (tested) in a third of scipy's
    time: OpTNon solves 32 per evaluation.  Besides scipy's argument checks, what is dropped is work
    P does not use: the left Schur vectors (gges ``jobvsl=0``, tgsen ``wantq=0``; the right ones, U,
    are the same bits) and the workspace queries (once per shape).  Only the checks that our callers
    can trip stay: non-finite data, a singular R, no stabilising solution (ValueError / LinAlgError
    with scipy's messages; U₀₀'s conditioning is LAPACK's 1-norm estimate, gecon, where scipy takes
    the 2-norm condition number of its U factor).
    """
    gesdd, gebal, geqrf, orgqr, gges, tgsen, getrf, gecon, getrs = _lapack()
    m, n = b.shape
    qr_lwork, orgqr_lwork, gges_lwork = _workspace(m, n)
    min_sv = gesdd(r, compute_uv=0)[1][-1]
    if min_sv == 0. or min_sv < np.spacing(1.) * _norm1(r):
        raise ValueError("Matrix r is numerically singular.")
    N = 2 * m + n
    H = np.empty((N, N))
    H[:m, :m] = a
    H[:m, m:2 * m] = 0.
    H[:m, 2 * m:] = b
    H[m:2 * m, :m] = -q
    H[m:2 * m, m:2 * m] = -a.T
    H[m:2 * m, 2 * m:] = -s
    H[2 * m:, :m] = s.T
    H[2 * m:, m:2 * m] = b.T
    H[2 * m:, 2 * m:] = r
    if not np.isfinite(H).all():
        raise ValueError("array must not contain infs or NaNs")

    M = np.abs(H)                           # |H| + |J| off the diagonal, J = diag(I_2n, 0)
    np.fill_diagonal(M, 0.)
    _, lo, hi, ps, _ = gebal(M, scale=1, permute=0, overwrite_a=1)
    sca = np.ones(N)
    sca[lo:hi + 1] = ps[lo:hi + 1]
    balanced = not np.all(np.abs(sca - 1.0) <= 1e-8 + 1e-5)  # np.allclose(sca, 1) without its ~50 µs
    if balanced:                            # powers of two: J stays diag(I, 0) exactly
        sca = np.log2(sca)
        half = np.round((sca[m:2 * m] - sca[:m]) / 2)
        sca = np.exp2(np.concatenate((half, -half, sca[2 * m:])))
        H *= sca[:, None] * np.reciprocal(sca)

    qr, tau = geqrf(H[:, -n:], lwork=qr_lwork)[:2]
    qqr = np.empty((N, N))
    qqr[:, :n] = qr
    Q = orgqr(qqr, tau, lwork=orgqr_lwork, overwrite_a=1)[0]
    HH = Q[:, n:].T.dot(H[:, :2 * m])
    JJ = Q[:2 * m, n:].T.dot(np.eye(2 * m))

    AA, BB, _, alphar, _, beta, _, Z, _, info = gges(_no_sort, HH, JJ, jobvsl=0, lwork=gges_lwork,
                                                     overwrite_a=1, overwrite_b=1, sort_t=0)
    if info == 2 * m + 1:
        raise linalg.LinAlgError("Something other than QZ iteration failed")
    lhp = np.zeros(2 * m, dtype=np.int32)   # Re(α/β) < 0 (scipy's ordqz(sort="lhp"))
    finite = beta != 0
    lhp[finite] = alphar[finite] / beta[finite] < 0.0
    reordered = tgsen(lhp, AA, BB, Z, Z, ijob=0, wantq=0, lwork=8 * m + 16, liwork=1,
                      overwrite_a=1, overwrite_b=1, overwrite_z=1)
    if reordered[-1] == 1:
        raise ValueError("Reordering of (A, B) failed: the problem is very ill-conditioned")
    u = reordered[6]
    u00, u10 = u[:m, :m], u[m:, :m]

    lu, piv, _ = getrf(u00)
    if gecon(lu, _norm1(u00))[0] < np.spacing(1.):
        raise linalg.LinAlgError("Failed to find a finite solution.")
    x = getrs(lu, piv, u10.T, trans=1)[0].T   # U₁₀U₀₀⁻¹
    if balanced:
        x *= sca[:m, None] * sca[:m]
    u_sym = u00.T.dot(u10)
    n_u_sym = _norm1(u_sym)
    if _norm1(u_sym - u_sym.T) > max(np.spacing(1000.), 0.1 * n_u_sym):
        raise linalg.LinAlgError("The associated Hamiltonian pencil has eigenvalues too close to the "
                                 "imaginary axis")
    return (x + x.T) / 2


def _no_sort(*_: object) -> None:
    return None


def solve_washout(problem: WashoutProblem) -> WashoutSolution:
    """F = R2⁻¹(BᵀP + R12ᵀ) with P the stabilising solution of eq. 4.33."""
    A, B = problem.A, problem.B
    R1, R12, R2 = problem.R1, problem.R12, problem.R2
    try:
        P = solve_care(A, B, R1, R2, R12)
    except (linalg.LinAlgError, ValueError) as exc:
        raise WashoutDesignError(f"optimal washout ({problem.layout}): the Riccati equation 4.33 has no "
                                 f"stabilising solution for these weights/models ({exc})") from None
    F = np.linalg.solve(R2, B.T @ P + R12.T)
    nn = problem.n_noise
    Fp, Fn = F[:, :-nn], F[:, -nn:]
    App, Apn, Bp = A[:-nn, :-nn], A[:-nn, -nn:], B[:-nn]
    Acl = App - Bp @ Fp
    if not np.all(np.linalg.eigvals(Acl).real < 0):
        raise WashoutDesignError(f"optimal washout ({problem.layout}): closed loop not stable "
                                 f"(max Re pole {np.linalg.eigvals(Acl).real.max():.3g})")
    Bcl = Apn - Bp @ Fn
    Sel = np.eye(Acl.shape[0])[problem.xc_slice]
    return WashoutSolution(problem=problem, F=F, P=P, W_matrices=StateMatrices(Acl, Bcl, -Fp, -Fn), Sel=Sel)


def solve_shifted_riccati(problem: WashoutProblem, eta: float, shifted: slice | None = None
                          ) -> tuple[np.ndarray, np.ndarray]:
    """(F(η), P(η)) of the shifted Riccati equation 4.65 (OpTNon, Anderson & Moore's e^{2ηt} cost).

    (A' + ηI)ᵀP + P(A' + ηI) − P B R2⁻¹ Bᵀ P + R1' = 0 with A' = A − B R2⁻¹ R12ᵀ and
    R1' = R1 − R12 R2⁻¹ R12ᵀ, i.e. eq. 4.33 with A replaced by A + ηI (solved with the cross term);
    F(η) = R2⁻¹(BᵀP(η) + R12ᵀ) (eq. 4.63), u_S = −F(η) x.

    Decision (documented): the shift ηI acts on the states selected by ``shifted`` (default: the
    controlled states [x_e, x_c]); the exogenous noise states x_n (= u_V, uncontrollable) always
    keep A_n = −diag(γ) — shifted, they would be unstable and uncontrollable for η ≥ min γ and
    eq. 4.65 would have no stabilising solution.
    """
    if not (np.isfinite(eta) and eta >= 0):
        raise WashoutDesignError(f"shifted Riccati: eta must be finite and ≥ 0, got {eta!r}")
    n = problem.A.shape[0]
    shift = np.zeros(n)
    shift[shifted if shifted is not None else slice(0, n - problem.n_noise)] = 1.0
    shift[n - problem.n_noise:] = 0.0
    A = problem.A + eta * np.diag(shift)
    try:
        P = solve_care(A, problem.B, problem.R1, problem.R2, problem.R12)
    except (linalg.LinAlgError, ValueError) as exc:
        raise WashoutDesignError(f"shifted Riccati eq. 4.65 (eta = {eta:.4g}): no stabilising solution "
                                 f"({exc})") from None
    F = np.linalg.solve(problem.R2, problem.B.T @ P + problem.R12.T)
    return F, P
