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
from typing import Callable, Dict, List, Mapping

import numpy as np

from . import eso as eso_mod


@dataclass
class Gains:
    """Per-joint gains in BODY numbering plus the observer gain law."""

    p: int
    ka: np.ndarray
    kb: np.ndarray
    L_cont: np.ndarray                         # (n, m) continuous observer gains
    obs_gain: Callable[[float], np.ndarray]    # T -> (n, m) discrete current-observer gains
    adapt_min: float = 1.0
    adapt_max: float = 1.0
    design: str = "bandwidth"

    @property
    def m(self) -> int:
        return len(self.ka)

    def reversed(self) -> "Gains":
        """The same gains in the other numbering (mode b): joint order reversed, no sign."""
        fn = self.obs_gain
        return Gains(self.p, self.ka[::-1].copy(), self.kb[::-1].copy(), self.L_cont[:, ::-1].copy(),
                     lambda T: np.asarray(fn(T))[:, ::-1], self.adapt_min, self.adapt_max, self.design)


def _vec(v, m=5):
    return np.broadcast_to(np.asarray(v, float), (m,)).copy()


def lqr_double_integrator(q_a: float, q_b: float, r: float, scale: float = 1.0):
    """Continuous LQR gains (ka, kb) of Delta'' = a; solved with time scaled by ``scale``."""
    from scipy.linalg import solve_continuous_are

    # tau = scale t: dz/dtau = A z + B a / scale^2 with z = [Delta, Delta'/scale]
    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    B = np.array([[0.0], [1.0]])
    Q = np.diag([q_a, q_b])
    P = solve_continuous_are(A, B, Q, np.array([[r]]))
    res = A.T @ P + P @ A - P @ B @ B.T @ P / r + Q
    if np.abs(res).max() > 1e-8 * max(1.0, np.abs(P).max()):
        raise ValueError("LQR Riccati residual too large")
    Ks = (B.T @ P / r)[0]
    return Ks[0] * scale ** 2, Ks[1] * scale


def design(h: Mapping, period: float) -> Gains:
    """Gains from the ``hadrc`` parameter section."""
    p = int(h["p"])
    kind = str(h.get("gain_design", "bandwidth"))
    wc = _vec(h["wc"])
    wo = _vec(h["wo"])
    if kind == "bandwidth":
        ka, kb = wc ** 2, 2.0 * wc
        L_cont = np.stack([eso_mod.continuous_bandwidth_gain(p, w) for w in wo], axis=1)

        def obs_gain(T, wo=wo):
            return np.stack([eso_mod.discrete_pole_gain(p, T, w) for w in wo], axis=1)
    elif kind == "riccati":
        qa, qb = (float(x) for x in h["q_ctrl"])
        r = float(h["r_ctrl"])
        ka = np.zeros(5)
        kb = np.zeros(5)
        for i, w in enumerate(wc):
            ka[i], kb[i] = lqr_double_integrator(qa, qb, r, scale=w)
        qo, ro = float(h["q_obs"]), float(h["r_obs"])
        L_cont = np.stack([eso_mod.continuous_bandwidth_gain(p, w) for w in wo], axis=1)

        def obs_gain(T, p=p, qo=qo, ro=ro):
            return np.repeat(eso_mod.kalman_gain(p, T, qo, ro)[:, None], 5, axis=1)
    else:
        raise ValueError(f"hadrc.gain_design must be bandwidth or riccati, got {kind!r}")
    adaptive = bool(h.get("_adaptive", True))
    return Gains(p, ka, kb, L_cont, obs_gain,
                 float(h.get("adapt_min_scale", 1.0)) if adaptive else 1.0,
                 float(h.get("adapt_max_scale", 1.0)) if adaptive else 1.0, kind)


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
        lines.append("certificate: " + ("ACCEPTED" if self.ok else "REJECTED (" + ", ".join(self.failed) + ")"))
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


def certify(gains: Gains, period: float, cert: Mapping, joints_label=None) -> Certificate:
    """Run the six checks for every joint; see module docstring."""
    from scipy.linalg import solve_continuous_lyapunov

    p = gains.p
    n = p + 3
    tmin = float(cert.get("period_min", period))
    tmax = float(cert.get("period_max", period))
    periods = sorted({tmin, period, tmax, 0.5 * (tmin + tmax)})
    scales = sorted({gains.adapt_min, 1.0, gains.adapt_max})
    l1, l2, l3 = (float(cert[k]) for k in ("lambda1", "lambda2", "lambda3"))
    qr, ql, eps = float(cert["q_r"]), float(cert["q_l"]), float(cert["epsilon"])
    checks: List[Check] = []

    # 1. controller Hurwitz
    worst = -np.inf
    for j in range(gains.m):
        for s in scales:
            ka, kb = gains.ka[j] * s, gains.kb[j] * math.sqrt(s)
            worst = max(worst, np.linalg.eigvals(_chain_cl(ka, kb)).real.max())
    checks.append(Check("controller_hurwitz", bool(worst < 0),
                        f"max Re eig(A - BK) = {worst:.4g} (adaptive scales {scales})",
                        {"max_re": float(worst)}))
    # 2. observer Hurwitz
    worst = -np.inf
    for j in range(gains.m):
        worst = max(worst, np.linalg.eigvals(_observer_cont(p, gains.L_cont[:, j])).real.max())
    checks.append(Check("observer_hurwitz", bool(worst < 0), f"max Re eig(A + LC) = {worst:.4g}",
                        {"max_re": float(worst)}))
    # 3. discrete observer
    worst = 0.0
    C = np.zeros(n)
    C[0] = 1.0
    for T in periods:
        Ad, _ = eso_mod.zoh(p, T)
        Ld = np.asarray(gains.obs_gain(T))
        for j in range(gains.m):
            E = (np.eye(n) - np.outer(Ld[:, j], C)) @ Ad
            worst = max(worst, np.abs(np.linalg.eigvals(E)).max())
    checks.append(Check("observer_discrete", bool(worst < 1.0),
                        f"max |eig((I - Ld C) Ad)| = {worst:.4f} over T in [{tmin}, {tmax}] s",
                        {"rho": float(worst)}))
    # 4. sampled closed loop
    worst = 0.0
    for T in periods:
        Ld = np.asarray(gains.obs_gain(T))
        for j in range(gains.m):
            for s in scales:
                Mcl = sampled_loop(p, T, gains.ka[j] * s, gains.kb[j] * math.sqrt(s), Ld[:, j])
                worst = max(worst, np.abs(np.linalg.eigvals(Mcl)).max())
    checks.append(Check("loop_discrete", bool(worst < 1.0),
                        f"max |eig| of the sampled loop = {worst:.4f} over the period and adaptive ranges",
                        {"rho": float(worst)}))
    # 5. Riccati (eq. 26) in scaled coordinates Delta_s = [Delta_a, Delta_b / wc]
    ok_r, detail_r, vals = True, "", {}
    for j in range(gains.m):
        ka, kb = gains.ka[j], gains.kb[j]
        w = math.sqrt(abs(ka)) or 1.0
        S = np.diag([1.0, w])                 # Delta = S Delta_s
        Si = np.diag([1.0, 1.0 / w])
        As = Si @ _chain_cl(ka, kb) @ S / w   # time scaled by w as well
        R = (l1 + l2) * np.eye(2)
        Q = qr * np.eye(2)
        try:
            H, res, eigH, eigcl = solve_riccati_plus(As, R, Q)
        except ValueError as exc:
            ok_r, detail_r = False, f"joint {j + 1}: {exc}"
            break
        rel = np.abs(res).max() / max(1.0, np.abs(H).max())
        vals[f"j{j + 1}_min_eig_H"] = float(eigH.min())
        if not (eigH.min() > 0 and rel < 1e-8 and eigcl.real.max() < 0):
            ok_r = False
            detail_r = (f"joint {j + 1}: min eig H = {eigH.min():.3g}, residual {rel:.2g}, "
                        f"max Re eig(A_K + R H) = {eigcl.real.max():.3g}")
            break
        detail_r = (f"H > 0 for all joints (min eig {min(v for v in vals.values()):.3g}), "
                    f"residual <= {rel:.2g}, lambda1 + lambda2 = {l1 + l2:g}, Q_R = {qr:g} I (scaled)")
    checks.append(Check("riccati", ok_r, detail_r, vals))
    # 6. Lyapunov (eq. 27) for the estimation error z0 = [e_a, e_b, rho~]
    ok_l, detail_l = True, ""
    min_eig = np.inf
    for j in range(gains.m):
        Pi2 = _observer_cont(p, gains.L_cont[:, j])
        wo = float(np.abs(gains.L_cont[0, j]) / n) or 1.0
        S = np.diag([wo ** -i for i in range(n)])   # scaled state, time scaled by wo
        Pi2s = np.linalg.inv(S) @ Pi2 @ S / wo
        Pi1 = np.zeros((2, n))
        Pi1[1, 1] = -gains.kb[j]
        Pi1[1, 2] = -1.0
        Pi1s = Pi1 @ S / wo
        rhs = Pi2s.T @ (l3 * np.eye(n)) @ Pi2s + Pi1s.T @ Pi1s / (l1 * eps) + ql * np.eye(n)
        try:
            M = solve_continuous_lyapunov(Pi2s.T, -rhs)
        except Exception as exc:  # pragma: no cover - scipy failure
            ok_l, detail_l = False, f"joint {j + 1}: {exc}"
            break
        M = 0.5 * (M + M.T)
        res = M @ Pi2s + Pi2s.T @ M + rhs
        rel = np.abs(res).max() / max(1.0, np.abs(M).max())
        e = np.linalg.eigvalsh(M).min()
        min_eig = min(min_eig, e)
        if not (e > 0 and rel < 1e-8):
            ok_l = False
            detail_l = f"joint {j + 1}: min eig M = {e:.3g}, residual {rel:.2g}"
            break
        detail_l = f"M > 0 for all joints (min eig {min_eig:.3g}, scaled), residual <= {rel:.2g}"
    checks.append(Check("lyapunov", ok_l, detail_l, {"min_eig_M": float(min_eig)}))
    return Certificate(checks)
