"""Gain certificate (Remark 4, Theorem 1): the defaults pass; one bad gain set per condition
fails that condition; the riccati design passes; the wbrd_certify command prints it and
returns 1 for a failing params file.
"""

import dataclasses

import numpy as np
import pytest

from wbrd_control import eso, gains
from wbrd_control import params as params_mod
from wbrd_control.certify_cli import main as certify_main

PARAMS, ROBOT = params_mod.load()
T = ROBOT.control_period


def _design(**hadrc):
    p = params_mod.override(PARAMS, {"hadrc." + k: v for k, v in hadrc.items()})
    return gains.design(p.hadrc, T, p.adaptive)


def _cert(g, **cert):
    return gains.certify(g, T, dataclasses.replace(PARAMS.certificate, **cert))


def test_defaults_accepted():
    cert = _cert(_design())
    assert cert.ok, cert.text()
    assert [c.name for c in cert.checks] == [
        "controller_hurwitz",
        "observer_hurwitz",
        "observer_discrete",
        "loop_discrete",
        "riccati",
        "lyapunov",
    ]


def test_riccati_design_accepted():
    g = _design(gain_design="riccati")
    assert np.all(g.ka > 0) and np.all(g.kb > 0)
    cert = _cert(g)
    assert cert.ok, cert.text()


def _bad(name):
    g = _design()
    cert = {}
    if name == "controller_hurwitz":
        g.ka = g.ka.copy()
        g.ka[2] = -4.0
    elif name == "observer_hurwitz":
        g.L_cont = np.stack([eso.continuous_bandwidth_gain(g.p, -30.0)] * 5, axis=1)
    elif name == "observer_discrete":
        g.obs_gain = lambda T, p=g.p: np.stack([eso.euler_gain(p, T, 60.0)] * 5, axis=1)  # wo T > 2
    elif name == "loop_discrete":
        g = _design(wc=[40.0] * 5)
    elif name == "riccati":
        cert = dict(lambda1=20.0, lambda2=20.0)
    elif name == "lyapunov":
        g.L_cont = np.stack([eso.continuous_bandwidth_gain(g.p, -30.0)] * 5, axis=1)
    return g, cert


@pytest.mark.parametrize(
    "name",
    ["controller_hurwitz", "observer_hurwitz", "observer_discrete", "loop_discrete", "riccati", "lyapunov"],
)
def test_bad_gain_set_rejected(name):
    g, c = _bad(name)
    cert = _cert(g, **c)
    assert not cert.ok
    assert name in cert.failed, cert.text()


def test_single_condition_failures_are_isolated():
    # the discrete-only and Riccati-only bad sets pass the continuous Hurwitz checks
    g, c = _bad("observer_discrete")
    cert = _cert(g)
    assert "observer_hurwitz" not in cert.failed and "controller_hurwitz" not in cert.failed
    g, c = _bad("riccati")
    assert _cert(g, **c).failed == ["riccati"]
    g, c = _bad("loop_discrete")
    assert _cert(g).failed == ["loop_discrete"]


def test_riccati_solution_residual():
    A = np.array([[0.0, 1.0], [-1.0, -2.0]])
    H, res, eigH, eigcl = gains.solve_riccati_plus(A, 0.05 * np.eye(2), 0.1 * np.eye(2))
    assert np.abs(res).max() < 1e-12 and eigH.min() > 0 and eigcl.real.max() < 0


def test_numpy_lyapunov_and_lqr_match_scipy():
    """The start-up path solves its small Lyapunov and LQR equations with numpy only; scipy
    (a test dependency here) is the reference."""
    from scipy.linalg import solve_continuous_are, solve_continuous_lyapunov

    rng = np.random.default_rng(3)
    for n in (2, 3, 4, 5):
        A = rng.normal(size=(n, n)) - 3.0 * n * np.eye(n)  # Hurwitz
        Q = rng.normal(size=(n, n))
        Q = Q @ Q.T
        X = gains.solve_lyapunov(A, Q)
        assert np.allclose(X, solve_continuous_lyapunov(A, Q), rtol=1e-10, atol=1e-12)
        assert np.abs(A @ X + X @ A.T - Q).max() < 1e-10 * max(1.0, np.abs(X).max())
    ka, kb = gains.lqr_double_integrator(4.0, 0.5, 0.01, scale=10.0)
    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    B = np.array([[0.0], [1.0]])
    P = solve_continuous_are(A, B, np.diag([4.0, 0.5]), np.array([[0.01]]))
    K = (B.T @ P / 0.01)[0]
    assert np.allclose([ka, kb], [K[0] * 10.0**2, K[1] * 10.0], rtol=1e-9)  # solved time-scaled


def test_certify_command(tmp_path, capsys):
    assert certify_main([]) == 0
    assert "ACCEPTED" in capsys.readouterr().out
    bad = tmp_path / "bad.yaml"
    bad.write_text(
        "wbrd_controller:\n  ros__parameters:\n    hadrc:\n      wc: [40.0, 40.0, 40.0, 40.0, 40.0]\n"
    )
    assert certify_main(["--params-file", str(bad)]) == 1
    out = capsys.readouterr().out
    assert "[FAIL] loop_discrete" in out and "REJECTED" in out
