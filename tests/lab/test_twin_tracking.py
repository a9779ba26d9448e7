"""Tracking on the pybullet twin, bounded from the measured figures: each controller's RMS
error on the nominal twin (config as is, through the rendered camera and the vision
pipeline, one gait cycle, in-process runner ``wbrd_inprocess``) at <= 1.5 x its measured
value, H-ADRC at <= 0.5 x PD on the same twin, and the broken controller (H-ADRC with its
disturbance estimate switched off: rhohat_0 not used by the law, a params-file fixture)
above H-ADRC's bound, so the bound can fail.

Measured 22 Dec 2026 (the runs are deterministic: the same digits on every repeat), with
    .venv/lib/wbrd_lab/wbrd_inprocess --controller C --cycles 1 --measurement M
                   image (camera)   joint_states
    hadrc          0.01361 rad      0.00683 rad
    pd             0.03866          0.03366
    pid            0.03684          0.03230
    hadrc no rho   0.02693          0.02412     (--params-file: disturbance_estimate: false)
H-ADRC / PD = 0.352 (image). Margins: 1.5 x measured for each RMS (a regression of a third
fails; the broken controller is 1.98 x H-ADRC's figure); 0.5 for H-ADRC / PD (measured
0.35). A figure below half its measured value also fails: the metric or the run changed
(e.g. a reference compared with itself), re-measure and restate the figures."""

from pathlib import Path

import pytest

from graph_util import VENV, run_json

MEASURED = {"hadrc": 0.01361, "pd": 0.03866, "pid": 0.03684}  # rad, image, 1 cycle
MARGIN = 1.5
HADRC_OVER_PD = 0.5  # bound; measured 0.352
NO_RHO = """/**/wbrd_controller:
  ros__parameters:
    disturbance_estimate: false   # the broken controller: rhohat_0 not used by the law
"""


def _runner() -> Path:
    """The installed ``wbrd_inprocess`` (where ``ros2 run <pkg> wbrd_inprocess`` finds it)."""
    found = sorted((VENV / "lib").glob("*/wbrd_inprocess"))
    assert len(found) == 1, f"wbrd_inprocess installed {len(found)} times: {found} (scripts/setup.sh)"
    return found[0]


def _walk(controller: str, *extra: str) -> dict:
    report, _ = run_json(
        [_runner(), "--controller", controller, "--cycles", "1", "--measurement", "image", *extra],
        timeout=600,
    )
    assert report["outcome"] == "done" and report["violations"] == 0, report
    return report


@pytest.fixture(scope="module")
def nominal():
    return {c: _walk(c) for c in MEASURED}


@pytest.fixture
def broken_controller(tmp_path):
    """H-ADRC with its disturbance estimate zeroed (the ablation switch of config/control.yaml)."""
    f = tmp_path / "no_rho.yaml"
    f.write_text(NO_RHO)
    return _walk("hadrc", "--params-file", str(f))


@pytest.mark.parametrize("controller", sorted(MEASURED))
def test_nominal_twin_rms_within_its_measured_figure(nominal, controller):
    rms = nominal[controller]["rms"]
    print(f"{controller}: rms {rms:.5f} rad (measured {MEASURED[controller]}, bound x{MARGIN})")
    assert 0.5 * MEASURED[controller] <= rms <= MARGIN * MEASURED[controller]


def test_hadrc_beats_pd_on_the_pybullet_twin(nominal):
    ratio = nominal["hadrc"]["rms"] / nominal["pd"]["rms"]
    print(f"hadrc / pd on the twin: {ratio:.3f}")
    assert ratio <= HADRC_OVER_PD


def test_a_controller_without_its_disturbance_estimate_fails_the_bound(broken_controller):
    rms = broken_controller["rms"]
    print(f"hadrc without rhohat_0: rms {rms:.5f} rad against the bound {MARGIN * MEASURED['hadrc']:.5f}")
    assert rms > MARGIN * MEASURED["hadrc"]
