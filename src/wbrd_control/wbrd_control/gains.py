"""Gain design and certificate (paper Remark 4, Theorem 1, eq. 24-28).

Design, per joint (after g = D^-1 decoupling every joint sees the same chain):

* ``bandwidth``: K_a = wc^2, K_b = 2 wc (A - BK has a double pole at -wc); observer poles all
  at -wo (continuous gain for the Hurwitz check, exact discrete image exp(-wo T) for the ZOH
  current observer, see eso.py).
* ``riccati``: K from the continuous LQR of the error double integrator (time-scaled by wc
  so the CARE is well conditioned), observer gain = steady-state discrete Kalman gain.

Certificate conditions (each named; the node refuses to start and names the first failure):

1. ``controller_hurwitz``: A - B K Hurwitz (for the adaptive range K_a in [k_min, k_max]).
2. ``observer_hurwitz``: A + L C of the continuous ESO Hurwitz (Pi_2 of Theorem 1).
3. ``observer_discrete``: spectral radius of (I - Ld C) Ad(T) < 1 over [period_min, period_max].
4. ``loop_discrete``: the sampled closed loop (ZOH plant chain + current observer + law,
   per joint) has spectral radius < 1 over the period range and the adaptive range.
5. ``riccati``: Ric(H) = H A_K + A_K^T H + H (L1 + L2) H + Q_R = 0 has a symmetric H > 0
   whose closed loop A_K + (L1 + L2) H is Hurwitz (then Ric(H) <= 0 is feasible, eq. 26),
   solved from the Hamiltonian in scaled coordinates; residual and eigenvalues checked.
6. ``lyapunov``: eq. 27 with equality, M Pi_2 + Pi_2^T M = -(Pi_2^T L3 Pi_2 + Pi_1^T L1^-1 Pi_1 / eps
   + Q_L), has M = M^T > 0; residual checked.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Dict, List, Sequence

import numpy as np

from . import eso as eso_mod
from .params import CertificateParams, HadrcParams


@dataclass
class Gains:
    """Per-joint gains in BODY numbering plus the observer gain law."""

    p: int
    ka: np.ndarray
    kb: np.ndarray
    L_cont: np.ndarray  # (n, m) continuous observer gains
    obs_gain: Callable[[float], np.ndarray]  # T -> (n, m) discrete current-observer gains
    adapt_min: float  # adaptive K_a range, x K_a0 (1, 1 when not adaptive)
    adapt_max: float
    design: str  # 'bandwidth' | 'riccati'

    @property
    def m(self) -> int:
        return len(self.ka)

    def reversed(self) -> Gains:
        """The same gains in the other numbering (mode b): joint order reversed, no sign."""
        fn = self.obs_gain
        return Gains(
            self.p,
            self.ka[::-1].copy(),
            self.kb[::-1].copy(),
            self.L_cont[:, ::-1].copy(),
            lambda T: np.asarray(fn(T))[:, ::-1],
            self.adapt_min,
            self.adapt_max,
            self.design,
        )


def _vec(v, m=5):
    return np.broadcast_to(np.asarray(v, float), (m,)).copy()


def lqr_double_integrator(q_a: float, q_b: float, r: float, scale: float = 1.0):
    """Continuous LQR gains (ka, kb) of Delta'' = a; solved with time scaled by ``scale``
    (the CARE A^T P + P A - P B R^-1 B^T P + Q = 0 through :func:`solve_riccati_plus`)."""
    # tau = scale t: dz/dtau = A z + B a / scale^2 with z = [Delta, Delta'/scale]
    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    B = np.array([[0.0], [1.0]])
    Q = np.diag([q_a, q_b])
    try:
        P = solve_riccati_plus(A, -B @ B.T / r, Q)[0]
    except ValueError as exc:
        raise ValueError(f"LQR Riccati: {exc}") from exc
    res = A.T @ P + P @ A - P @ B @ B.T @ P / r + Q
    if np.abs(res).max() > 1e-8 * max(1.0, np.abs(P).max()):
        raise ValueError("LQR Riccati residual too large")
    Ks = (B.T @ P / r)[0]
    return Ks[0] * scale**2, Ks[1] * scale


def design(h: HadrcParams, period: float, adaptive: bool) -> Gains:
    """Gains from the ``hadrc`` parameter section (``adaptive``: eq. 48 range of K_a)."""
    p = h.p
    wc = _vec(h.wc)
    wo = _vec(h.wo)
    if h.gain_design == "bandwidth":
        ka, kb = wc**2, 2.0 * wc

        def obs_gain(T, wo=wo, qo=None, ro=None):  # one signature with the riccati variant
            return np.stack([eso_mod.discrete_pole_gain(p, T, w) for w in wo], axis=1)
    elif h.gain_design == "riccati":
        qa, qb = h.q_ctrl
        ka = np.zeros(5)
        kb = np.zeros(5)
        for i, w in enumerate(wc):
            ka[i], kb[i] = lqr_double_integrator(qa, qb, h.r_ctrl, scale=w)

        def obs_gain(T, wo=None, qo=h.q_obs, ro=h.r_obs):
            return np.repeat(eso_mod.kalman_gain(p, T, qo, ro)[:, None], 5, axis=1)
    else:
        raise ValueError(f"hadrc.gain_design must be bandwidth or riccati, got {h.gain_design!r}")
    L_cont = np.stack([eso_mod.continuous_bandwidth_gain(p, w) for w in wo], axis=1)
    return Gains(
        p,
        ka,
        kb,
        L_cont,
        obs_gain,
        h.adapt_min_scale if adaptive else 1.0,
        h.adapt_max_scale if adaptive else 1.0,
        h.gain_design,
    )


# ---------------------------------------------------------------------------- certificate
@dataclass
class Check:
    name: str
    ok: bool
    detail: str
    values: Dict[str, float] = field(default_factory=dict)


@dataclass
class Certificate:
    checks: List[Check]

    @property
    def ok(self) -> bool:
        return all(c.ok for c in self.checks)

    @property
    def failed(self) -> List[str]:
        return [c.name for c in self.checks if not c.ok]

    def text(self) -> str:
        lines = []
        for c in self.checks:
            lines.append(f"[{'PASS' if c.ok else 'FAIL'}] {c.name}: {c.detail}")
        lines.append(
            "certificate: " + ("ACCEPTED" if self.ok else "REJECTED (" + ", ".join(self.failed) + ")")
        )
        return "\n".join(lines)


def _chain_cl(ka, kb):
    return np.array([[0.0, 1.0], [-ka, -kb]])


def _observer_cont(p, Lc):
    A, B, C = eso_mod.chain_matrices(p)
    return A - np.outer(Lc, C)


def sampled_loop(p: int, T: float, ka: float, kb: float, Ld: np.ndarray) -> np.ndarray:
    """Closed-loop matrix of one joint at period T: ZOH plant + current observer + law (eq. 23).

    Coordinates [x_a, x_b, e] with e = xhat - [x_a, x_b, rho] the estimation error; the true
    disturbance chain is exogenous (it is not changed by feedback) and drops out:
        u_k  = -ka xhat_a - kb xhat_b - rhohat_0
        x+   = Ad2 x + Bd2 (u_k + rho_0)  = (Ad2 - Bd2 K) x - Bd2 [ka, kb, 1, 0..] e
        e+   = (I - Ld C) Ad e
    """
    n = p + 3
    Ad, _ = eso_mod.zoh(p, T)
    Ad2 = np.array([[1.0, T], [0.0, 1.0]])
    Bd2 = np.array([T * T / 2.0, T])
    C = np.zeros(n)
    C[0] = 1.0
    Kx = np.array([ka, kb])
    Ke = np.zeros(n)
    Ke[0], Ke[1], Ke[2] = ka, kb, 1.0
    top = np.hstack([Ad2 - np.outer(Bd2, Kx), -np.outer(Bd2, Ke)])
    bot = np.hstack([np.zeros((n, 2)), (np.eye(n) - np.outer(Ld, C)) @ Ad])
    return np.vstack([top, bot])


def solve_riccati_plus(A: np.ndarray, R: np.ndarray, Q: np.ndarray):
    """H A + A^T H + H R H + Q = 0 (R, Q >= 0) via the stable subspace of the Hamiltonian.

    Returns (H, residual, eig(H), eig(A + R H)) or raises ValueError if no stabilising
    solution exists (Hamiltonian eigenvalues on the imaginary axis).
    """
    n = A.shape[0]
    Ham = np.block([[A, R], [-Q, -A.T]])
    w, V = np.linalg.eig(Ham)
    if np.min(np.abs(w.real)) < 1e-9 * max(1.0, np.abs(w).max()):
        raise ValueError("Hamiltonian has imaginary-axis eigenvalues: Riccati infeasible")
    stable = w.real < 0
    if stable.sum() != n:
        raise ValueError("Hamiltonian stable subspace has wrong dimension")
    U = V[:, stable]
    U1, U2 = U[:n], U[n:]
    H = np.real(U2 @ np.linalg.inv(U1))
    H = 0.5 * (H + H.T)
    res = H @ A + A.T @ H + H @ R @ H + Q
    return H, res, np.linalg.eigvalsh(H), np.linalg.eigvals(A + R @ H)


def _e0(n: int) -> np.ndarray:
    C = np.zeros(n)
    C[0] = 1.0
    return C


def check_controller_hurwitz(g: Gains, scales: Sequence[float]) -> Check:
    """1. A - B K Hurwitz for every joint over the adaptive range (K_b = K_b0 sqrt(scale))."""
    worst = max(
        np.linalg.eigvals(_chain_cl(g.ka[j] * s, g.kb[j] * math.sqrt(s))).real.max()
        for j in range(g.m)
        for s in scales
    )
    return Check(
        "controller_hurwitz",
        bool(worst < 0),
        f"max Re eig(A - BK) = {worst:.4g} (adaptive scales {list(scales)})",
        {"max_re": float(worst)},
    )


def check_observer_hurwitz(g: Gains) -> Check:
    """2. A + L C of the continuous ESO Hurwitz (Pi_2 of Theorem 1)."""
    worst = max(np.linalg.eigvals(_observer_cont(g.p, g.L_cont[:, j])).real.max() for j in range(g.m))
    return Check(
        "observer_hurwitz", bool(worst < 0), f"max Re eig(A + LC) = {worst:.4g}", {"max_re": float(worst)}
    )


def check_observer_discrete(g: Gains, periods: Sequence[float]) -> Check:
    """3. Spectral radius of (I - Ld C) Ad(T) < 1 over the period range."""
    n = g.p + 3
    C = _e0(n)
    worst = 0.0
    for T in periods:
        Ad, _ = eso_mod.zoh(g.p, T)
        Ld = np.asarray(g.obs_gain(T))
        for j in range(g.m):
            E = (np.eye(n) - np.outer(Ld[:, j], C)) @ Ad
            worst = max(worst, np.abs(np.linalg.eigvals(E)).max())
    return Check(
        "observer_discrete",
        bool(worst < 1.0),
        f"max |eig((I - Ld C) Ad)| = {worst:.4f} over T in [{min(periods)}, {max(periods)}] s",
        {"rho": float(worst)},
    )


def check_loop_discrete(g: Gains, periods: Sequence[float], scales: Sequence[float]) -> Check:
    """4. The sampled closed loop (``sampled_loop``) has spectral radius < 1 over the period
    and adaptive ranges."""
    worst = 0.0
    for T in periods:
        Ld = np.asarray(g.obs_gain(T))
        for j in range(g.m):
            for s in scales:
                Mcl = sampled_loop(g.p, T, g.ka[j] * s, g.kb[j] * math.sqrt(s), Ld[:, j])
                worst = max(worst, np.abs(np.linalg.eigvals(Mcl)).max())
    return Check(
        "loop_discrete",
        bool(worst < 1.0),
        f"max |eig| of the sampled loop = {worst:.4f} over the period and adaptive ranges",
        {"rho": float(worst)},
    )


def check_riccati(g: Gains, cert: CertificateParams) -> Check:
    """5. Riccati (eq. 26) per joint in scaled coordinates Delta_s = [Delta_a, Delta_b / wc]."""
    l12, qr = cert.lambda1 + cert.lambda2, cert.q_r
    vals: Dict[str, float] = {}
    detail = ""
    for j in range(g.m):
        ka, kb = g.ka[j], g.kb[j]
        w = math.sqrt(abs(ka)) or 1.0
        S = np.diag([1.0, w])  # Delta = S Delta_s
        Si = np.diag([1.0, 1.0 / w])
        As = Si @ _chain_cl(ka, kb) @ S / w  # time scaled by w as well
        try:
            H, res, eigH, eigcl = solve_riccati_plus(As, l12 * np.eye(2), qr * np.eye(2))
        except ValueError as exc:
            return Check("riccati", False, f"joint {j + 1}: {exc}", vals)
        rel = np.abs(res).max() / max(1.0, np.abs(H).max())
        vals[f"j{j + 1}_min_eig_H"] = float(eigH.min())
        if not (eigH.min() > 0 and rel < 1e-8 and eigcl.real.max() < 0):
            return Check(
                "riccati",
                False,
                f"joint {j + 1}: min eig H = {eigH.min():.3g}, residual "
                f"{rel:.2g}, max Re eig(A_K + R H) = {eigcl.real.max():.3g}",
                vals,
            )
        detail = (
            f"H > 0 for all joints (min eig {min(vals.values()):.3g}), residual <= {rel:.2g}, "
            f"lambda1 + lambda2 = {l12:g}, Q_R = {qr:g} I (scaled)"
        )
    return Check("riccati", True, detail, vals)


def solve_lyapunov(A: np.ndarray, Q: np.ndarray) -> np.ndarray:
    """X with A X + X A^T = Q (A Hurwitz; a few states), by the Kronecker form
    (I (x) A + A (x) I) vec(X) = vec(Q), numpy only (no scipy import at start-up)."""
    n = A.shape[0]
    eye = np.eye(n)
    K = np.kron(eye, A) + np.kron(A, eye)
    return np.linalg.solve(K, Q.reshape(-1, order="F")).reshape((n, n), order="F")


def check_lyapunov(g: Gains, cert: CertificateParams) -> Check:
    """6. Lyapunov (eq. 27, equality) for the estimation error z0 = [e_a, e_b, rho~] per joint."""
    n = g.p + 3
    l1, l3, eps, ql = cert.lambda1, cert.lambda3, cert.epsilon, cert.q_l
    min_eig = np.inf
    detail = ""
    for j in range(g.m):
        Pi2 = _observer_cont(g.p, g.L_cont[:, j])
        wo = float(np.abs(g.L_cont[0, j]) / n) or 1.0
        S = np.diag([wo**-i for i in range(n)])  # scaled state, time scaled by wo
        Pi2s = np.linalg.inv(S) @ Pi2 @ S / wo
        Pi1 = np.zeros((2, n))
        Pi1[1, 1] = -g.kb[j]
        Pi1[1, 2] = -1.0
        Pi1s = Pi1 @ S / wo
        rhs = Pi2s.T @ (l3 * np.eye(n)) @ Pi2s + Pi1s.T @ Pi1s / (l1 * eps) + ql * np.eye(n)
        try:
            M = solve_lyapunov(Pi2s.T, -rhs)
        except np.linalg.LinAlgError as exc:  # singular: an eigenvalue pair sums to 0
            return Check("lyapunov", False, f"joint {j + 1}: {exc}", {"min_eig_M": float(min_eig)})
        M = 0.5 * (M + M.T)
        res = M @ Pi2s + Pi2s.T @ M + rhs
        rel = np.abs(res).max() / max(1.0, np.abs(M).max())
        e = np.linalg.eigvalsh(M).min()
        min_eig = min(min_eig, e)
        if not (e > 0 and rel < 1e-8):
            return Check(
                "lyapunov",
                False,
                f"joint {j + 1}: min eig M = {e:.3g}, residual {rel:.2g}",
                {"min_eig_M": float(min_eig)},
            )
        detail = f"M > 0 for all joints (min eig {min_eig:.3g}, scaled), residual <= {rel:.2g}"
    return Check("lyapunov", True, detail, {"min_eig_M": float(min_eig)})


def certify(gains: Gains, period: float, cert: CertificateParams) -> Certificate:
    """Run the six checks for every joint; see module docstring."""
    tmin, tmax = cert.period_min, cert.period_max
    periods = sorted({tmin, period, tmax, 0.5 * (tmin + tmax)})
    scales = sorted({gains.adapt_min, 1.0, gains.adapt_max})
    return Certificate(
        [
            check_controller_hurwitz(gains, scales),
            check_observer_hurwitz(gains),
            check_observer_discrete(gains, periods),
            check_loop_discrete(gains, periods, scales),
            check_riccati(gains, cert),
            check_lyapunov(gains, cert),
        ]
    )
