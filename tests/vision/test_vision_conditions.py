"""Imaging conditions a user with a real camera meets (issue 13, "Must show" 1): exposure,
white balance, coloured floors, flare, blur, JPEG, noise, distractors, lens distortion,
partial and full occlusion of one marker, and frames with nothing usable in them.

Every condition: no exception, no valid joint more than its measured worst + 0.3 deg off
(WORST_DEG), >= 98 % of frames with
all five joints valid (single frames, no history, both walking directions). One interior
marker hidden, on constant-rate and on accelerating (quintic) motions: never a valid joint
more than its measured worst + 0.5 deg off; with the controller's reference as hint (as the camera node gets it) the
issue's goal of >= 95 % of frames with all five joints valid or reconstructed within 1 deg
holds (95.8 % constant-rate, 97.5 % accelerating); without a hint the sign of the hidden joint
is lost near the straight pose (chain.in_straight_zone) and the share is 54.5 % / 54.9 %.
"""

import zlib

import numpy as np
import pytest

import synth
from synth import Effects, err_deg, random_pose, render
from wbrd_vision.pipeline import MarkerPipeline, SearchKind

W, H, S = 640, 480, 700.0
N = 60  # frames per condition

# Worst valid joint error per condition, deg, measured 22 Dec 2026 (the frames are seeded:
# the same figures on every run) with
#   .venv/bin/python -m pytest -q -s tests/vision/test_vision_conditions.py
# Bound: measured worst + MARGIN_DEG (about a third of a pixel of centroid error at this
# scale); the old bound, 5 deg for every condition, let a 10x regression pass.
WORST_DEG = {
    "blue_floor": 0.34,
    "blur": 0.35,
    "cool_wb": 0.29,
    "dark_clutter": 0.33,
    "distractors": 0.27,
    "exposure_random": 0.32,
    "exposure_x0.35": 0.38,
    "exposure_x1.6": 0.32,
    "flare": 0.31,
    "flare_near_marker": 1.35,
    "gain1.6_flare": 0.37,  # issue 24: 100 % fully valid (91 % over 100 frames with blue from 98)
    "warm_wb_no_calibration": 0.31,  # issue 24: 100 % (auto white balance, no calibration)
    "green_floor": 0.29,
    "green_wb": 0.33,
    "jpeg_q40": 0.44,
    "magenta_wb": 0.28,
    "noise_sigma10": 0.43,
    "warm_wb_on_warm_floor": 0.36,
    "white_balance_random_20pc": 0.35,
    "wood_floor": 0.28,
    "distortion": 0.25,
    "partial_rim_fit": 0.56,
    # one interior marker hidden (profile, hint): reconstructed joints
    "hidden_linear": 1.53,
    "hidden_quintic": 2.01,
    "hidden_linear_hint": 1.64,
    "hidden_quintic_hint": 1.91,
}
MARGIN_DEG = 0.3
HIDDEN_MARGIN_DEG = 0.5  # reconstructions: a hidden joint is inferred, not measured


def _wb(rng):
    return Effects(wb=tuple(rng.uniform(0.8, 1.2, 3)))


CONDITIONS = {
    "exposure_x0.35": lambda r: Effects(gain=0.35, noise=3.0),
    "exposure_x1.6": lambda r: Effects(gain=1.6),
    "exposure_random": lambda r: Effects(gain=r.uniform(0.35, 1.6)),
    "white_balance_random_20pc": _wb,
    "warm_wb_on_warm_floor": lambda r: Effects(wb=(1.2, 1.0, 0.8), floor=(1.0, 0.9, 0.75)),
    "cool_wb": lambda r: Effects(wb=(0.8, 1.0, 1.2)),
    "green_wb": lambda r: Effects(wb=(0.8, 1.2, 0.8)),
    "magenta_wb": lambda r: Effects(wb=(1.2, 0.8, 1.2)),
    "green_floor": lambda r: Effects(floor=(0.8, 1.0, 0.8)),
    "blue_floor": lambda r: Effects(floor=(0.8, 0.9, 1.1)),
    "wood_floor": lambda r: Effects(floor=(1.0, 0.8, 0.6)),
    "flare": lambda r: Effects(flare=120.0),
    # issue 24: the held-out conditions that failed (gain 1.6 with flare 79 %, a warm white
    # balance without calibration 81 %), here with this repo's renderer
    "gain1.6_flare": lambda r: Effects(gain=1.6, flare=120.0),
    "warm_wb_no_calibration": lambda r: Effects(wb=(1.2, 1.0, 0.8)),
    "flare_near_marker": lambda r: Effects(flare_near=200.0),
    "blur": lambda r: Effects(blur=2.0),
    "jpeg_q40": lambda r: Effects(jpeg=40),
    "noise_sigma10": lambda r: Effects(noise=10.0),
    "distractors": lambda r: Effects(distractors=4),
    "dark_clutter": lambda r: Effects(clutter=12),
}


def _frames(seed, n, fx_fn, k1=0.0):
    rng = np.random.default_rng(seed)
    for k in range(n):
        side = 1 if k % 2 == 0 else -1
        th, pts = random_pose(rng, W, H, S, side)
        if k1:
            pts = synth.distort_points(pts, W, H, k1)  # where the ideal centres land
        fx = fx_fn(rng)
        if k1:
            fx.k1 = k1
        yield render(pts if not k1 else _ideal(pts, k1), th, side, W, H, S, rng, fx)


def _ideal(distorted, k1):
    """Ideal (undistorted) positions whose distorted images are ``distorted``."""
    import cv2

    K = synth.camera_matrix(W, H)
    return cv2.undistortPoints(
        np.asarray(distorted, float).reshape(-1, 1, 2), K, np.array([k1, 0, 0, 0, 0.0]), P=K
    ).reshape(-1, 2)


def _check(cfg, frames):
    n = full = 0
    worst = 0.0
    for fr in frames:
        m = MarkerPipeline(cfg, tracking=False).process(fr.image)
        assert not m.reason.startswith("internal error"), m.reason
        e = err_deg(m.angles, fr.theta)
        ok = np.isfinite(e)
        n += 1
        full += int(ok.all())
        if ok.any():
            worst = max(worst, float(e[ok].max()))
    return n, full / n, worst


@pytest.mark.parametrize("name", sorted(CONDITIONS))
def test_condition(cfg, name):
    n, frac, worst = _check(cfg, _frames(zlib.crc32(name.encode()), N, CONDITIONS[name]))
    print(f"{name}: {frac:.1%} fully valid, worst valid joint {worst:.2f} deg over {n} frames")
    assert worst <= WORST_DEG[name] + MARGIN_DEG, (name, worst)
    assert frac >= 0.98, (name, frac)


def test_every_condition_has_its_measured_figure():
    assert set(CONDITIONS) < set(WORST_DEG)


def test_lens_distortion_with_calibration():
    """Barrel distortion (k1 = -0.15 at f = image width: ~10 px at the corners); the pipeline
    undistorts the centroids with the calibrated intrinsics."""
    from wbrd_vision.params import load_vision_config

    k1 = -0.15
    K = synth.camera_matrix(W, H)
    cfg = load_vision_config(
        overrides={
            "calibration": {
                "camera_matrix": [float(x) for x in K.ravel()],
                "dist_coeffs": [k1, 0.0, 0.0, 0.0, 0.0],
            }
        }
    )
    n, frac, worst = _check(cfg, _frames(31, N, lambda r: Effects(), k1=k1))
    print(f"distortion: {frac:.1%} fully valid, worst {worst:.2f} deg")
    assert worst <= WORST_DEG["distortion"] + MARGIN_DEG and frac >= 0.98
    # without the calibration the same frames read worse: the figure shows what calibration buys
    from wbrd_vision.params import load_vision_config as plain

    _, _, worst_raw = _check(plain(), _frames(31, N, lambda r: Effects(), k1=k1))
    assert worst_raw > worst


# ---------------------------------------------------------------------- occlusion
def _cut_box(p, r, frac, ang):
    """A grey box whose edge cuts a disc of radius r at centre p so that ~frac of it is hidden."""
    ds = np.linspace(0.0, 2 * r, 400)
    seg = (r * r * np.arccos((r - ds) / r) - (r - ds) * np.sqrt(np.maximum(2 * r * ds - ds * ds, 0))) / (
        np.pi * r * r
    )
    d = ds[np.argmin(np.abs(seg - frac))]
    c = np.asarray(p) + np.array([np.cos(ang), np.sin(ang)]) * (r - d + 2 * r)
    return ("box", float(c[0]), float(c[1]), 2 * r, 2 * r, float(np.degrees(ang)), (110.0, 110.0, 110.0))


def test_partly_hidden_marker_rim_fit(cfg):
    """A marker 8-50 % covered: the centre comes from a circle fitted to its visible rim, so
    the joints stay valid and within 1 deg (a plain centroid is biased up to ~2.5 deg)."""
    rng = np.random.default_rng(3)
    r = synth.ROBOT.marker_radius * S
    errs, valid, arcs, cover = [], 0, 0, []
    for k in range(100):
        th, p = random_pose(rng, W, H, S, 1)
        i = int(rng.integers(7))
        occ = [_cut_box(p[i], r, rng.uniform(0.08, 0.5), rng.uniform(0, 2 * np.pi))]
        fr = render(p, th, 1, W, H, S, rng, Effects(), occluders=occ)
        cover.append(fr.coverage[i])
        m = MarkerPipeline(cfg, tracking=False).process(fr.image)
        e = err_deg(m.angles, th)
        valid += int(np.isfinite(e).all())
        arcs += int(m.arc[i])
        errs.append(np.nanmax(e))
    print(
        f"partial 8-50 %: covered {min(cover):.2f}-{max(cover):.2f}, {valid}% valid, {arcs}% rim-fitted, "
        f"worst {np.nanmax(errs):.2f} deg"
    )
    assert min(cover) < 0.12 and max(cover) > 0.45
    assert valid >= 98 and np.nanmax(errs) <= WORST_DEG["partial_rim_fit"] + MARGIN_DEG


def _motion(rng, side, n, profile="linear"):
    """A smooth motion between two random poses (the gait moves slowly between frames):
    ``linear`` at a constant joint rate, ``quintic`` from rest to rest (10 s^3 - 15 s^4 +
    6 s^5: accelerating, as a gait phase; over 30 frames 2-4x the twin gait's largest
    acceleration)."""
    (ta, pa), (tb, pb) = random_pose(rng, W, H, S, side, frac=0.7), random_pose(rng, W, H, S, side, frac=0.7)

    def base(p):
        q = p * ([1.0, 1.0] if side > 0 else [-1.0, 1.0])
        return float(np.arctan2(q[1, 1] - q[0, 1], q[1, 0] - q[0, 0]))

    ba, bb = base(pa), base(pb)
    for i in range(n):
        f = i / (n - 1)
        if profile == "quintic":
            f = f * f * f * (10.0 + f * (-15.0 + 6.0 * f))
        th = (1 - f) * ta + f * tb
        p = synth.chain_points(th, (0, 0), (1 - f) * ba + f * bb, S)
        if side < 0:
            p[:, 0] = -p[:, 0]
        p += np.array([W, H]) / 2 - (p.min(axis=0) + p.max(axis=0)) / 2
        yield th, p


HINT_BIAS_DEG = 0.6  # the controller's tracking error per joint on randomised plants (twin)


@pytest.mark.parametrize(
    "profile,seed,hint,share",
    [
        ("linear", 77, False, 0.50),
        ("quintic", 6, False, 0.45),
        ("linear", 77, True, 0.95),
        ("quintic", 6, True, 0.95),
    ],
)
def test_one_interior_marker_hidden_is_reconstructed(cfg, profile, seed, hint, share):
    """After a few clean frames one interior marker is hidden for the rest of a smooth motion:
    no valid joint is ever > 5 deg off, reconstructions are flagged (Measurement.rebuilt).

    Without a hint the share of frames with all five joints within 1 deg is asserted at its
    measured level (54.5 % constant-rate, 54.9 % accelerating): the sign of the hidden joint
    is lost in the straight zone (chain.in_straight_zone). With a hint, as the camera node
    takes it from the controller's reference, the issue's goal holds: >= 95 %. The hint is
    what the camera node computes from the reference of the frame before (its value plus its
    rate times one frame; here the last two true angles extrapolated) plus the controller's
    tracking error (a constant offset per joint and motion, sigma HINT_BIAS_DEG). Frames in
    which the occluder also covers another marker (a folded chain brings a neighbour under
    it) are not "one marker hidden": they are counted apart and not scored."""
    rng = np.random.default_rng(seed)
    hrng = np.random.default_rng(seed + 1)  # the hint's own stream: the images stay the same
    r = synth.ROBOT.marker_radius * S
    n = good = flagged = other = 0
    worst = 0.0
    for s in range(24):
        side = 1 if s % 2 == 0 else -1
        k = 1 + s % 5
        pipe = MarkerPipeline(cfg)
        bias = np.radians(hrng.normal(0.0, HINT_BIAS_DEG, 5))
        past = []
        for i, (th, p) in enumerate(_motion(rng, side, 30, profile)):
            occ = (
                None
                if i < 3
                else [("ellipse", p[k, 0], p[k, 1], 1.6 * r, 1.6 * r, 0.0, (120.0, 120.0, 120.0))]
            )
            fr = render(p, th, side, W, H, S, rng, Effects(), occluders=occ)
            h = None
            if hint:
                h = (2.0 * past[-1] - past[-2] if len(past) >= 2 else th) + bias
            past.append(th)
            m = pipe.process(fr.image, hint=h)
            if i < 3:
                continue
            assert fr.coverage[k] == 1.0
            e = err_deg(m.angles, th)
            ok = np.isfinite(e)
            if ok.any():
                worst = max(worst, float(e[ok].max()))
            if np.delete(fr.coverage, k).max() > 0.0:
                other += 1
                continue
            n += 1
            good += int(ok.all() and e.max() <= 1.0)
            flagged += int(m.rebuilt[k])
    print(
        f"one interior marker hidden ({profile}, hint {hint}): {good}/{n} frames all five joints "
        f"within 1 deg = {good / n:.3f} ({flagged} flagged reconstructed; {other} frames with "
        f"another marker covered too, not scored), worst valid {worst:.2f} deg"
    )
    assert worst <= WORST_DEG[f"hidden_{profile}" + ("_hint" if hint else "")] + HIDDEN_MARGIN_DEG
    assert good >= share * n, (good, n)
    assert flagged >= good


# ---------------------------------------------------------------------- ambiguity
def test_mirror_distractor_keeps_the_joints_it_does_not_touch(cfg):
    """A distractor of marker 3's colour at the mirror position of marker 3 (link length from
    both neighbours): two chain fits are equally good. Without history the pipeline keeps the
    joints they agree on (1 and 5) instead of dropping all five; with history (the frame
    before was clean) it picks the right one and all five are valid."""
    import cv2

    rng = np.random.default_rng(9)
    th = np.radians([20.0, 35.0, -40.0, 30.0, -25.0])
    p = synth.chain_points(th, (0, 0), 0.0, S * 0.8)
    p += np.array([W, H]) / 2 - (p.min(axis=0) + p.max(axis=0)) / 2
    clean = render(p, th, 1, W, H, S * 0.8, rng, Effects())
    # mirror of marker 3 across the chord 2 -> 4
    a, b, c = p[2], p[4], p[3]
    u = (b - a) / np.hypot(*(b - a))
    foot = a + u * np.dot(c - a, u)
    mirror = 2 * foot - c
    img = clean.image.copy()
    r = synth.ROBOT.marker_radius * S * 0.8
    cv2.circle(
        img,
        tuple(int(round(v * 16)) for v in mirror),
        int(round(r * 16)),
        synth.RGB[synth.COLOURS[3]],
        -1,
        cv2.LINE_AA,
        4,
    )
    m = MarkerPipeline(cfg, tracking=False).process(img)
    assert m.reason.startswith("ambiguous markers: 3"), m.reason
    assert np.isfinite(m.angles[[0, 4]]).all() and np.isnan(m.angles[1:4]).all()
    assert err_deg(m.angles[[0, 4]], th[[0, 4]]).max() < 0.5
    pipe = MarkerPipeline(cfg, tracking=False)
    pipe.process(clean.image)
    m = pipe.process(img)
    assert np.isfinite(m.angles).all() and err_deg(m.angles, th).max() < 0.5


# ---------------------------------------------------------------------- never die
def _bad_frames(good):
    rng = np.random.default_rng(4)
    h, w = good.shape[:2]
    return {
        "black": np.zeros_like(good),
        "white": np.full_like(good, 255),
        "grey": np.full_like(good, 128),
        "uniform_orange": np.tile(np.array([255, 128, 0], np.uint8), (h, w, 1)),
        "noise": rng.integers(0, 256, good.shape, dtype=np.uint8),
        "smaller": np.ascontiguousarray(good[: h // 3, : w // 3]),
        "larger": np.tile(good, (2, 2, 1)),
        "tiny": np.ascontiguousarray(good[:16, :16]),
        "too_small": np.ascontiguousarray(good[:8, :8]),
        "mono": good[..., 0].copy(),
        "rgba": np.dstack([good, good[..., :1]]),
        "float": good.astype(np.float32),
        "none": None,
        "text": "frame",
        "non_contiguous": good[::2, ::2],
        "half_covered": np.where(np.arange(w)[None, :, None] < w // 2, 0, good).astype(np.uint8),
    }


@pytest.mark.parametrize("tracking", [False, True])
def test_no_frame_raises_and_the_pipeline_recovers(cfg, tracking):
    rng = np.random.default_rng(8)
    th, p = random_pose(rng, W, H, S, 1)
    good = render(p, th, 1, W, H, S, rng, Effects()).image
    pipe = MarkerPipeline(cfg, tracking=tracking)
    for name, bad in _bad_frames(good).items():
        assert np.isfinite(pipe.process(good).angles).all()
        m = pipe.process(bad)  # never raises
        assert not m.reason.startswith("internal error"), (name, m.reason)
        if name not in ("larger", "half_covered", "non_contiguous"):
            assert np.isnan(m.angles).all() and m.reason, (name, m.angles, m.reason)
        m = pipe.process(good)
        assert err_deg(m.angles, th).max() < 1.0, name
    assert pipe.process(good).search is (SearchKind.TRACK if tracking else SearchKind.FULL)


def test_calibrate_white_balance_from_a_reference_frame(tmp_path, cfg):
    """wbrd_calibrate white on a frame of the floor under a warm white balance writes gains
    that undo it; with auto white balance off, those gains alone make the warm frames valid."""
    import cv2

    from wbrd_vision.calibrate_cli import main as calibrate_main
    from wbrd_vision.params import load_vision_config

    rng = np.random.default_rng(12)
    fx = Effects(wb=(1.2, 1.0, 0.8), floor=(1.0, 0.9, 0.75))
    th, p = random_pose(rng, W, H, S, 1)
    ref = render(p, th, 1, W, H, S, rng, fx).image
    path = tmp_path / "ref.png"
    cv2.imwrite(str(path), cv2.cvtColor(ref, cv2.COLOR_RGB2BGR))
    out = tmp_path / "cal.yaml"
    assert calibrate_main(["white", "--source", str(path), "--out", str(out)]) == 0
    off = {"hsv": {"auto_white_balance": False}}
    cal = load_vision_config(extra_files=[str(out)], overrides=off)
    g = cal.calibration.white_balance
    assert g[0] < 0.9 and g[2] > 1.2, g
    _, frac_cal, worst = _check(cal, _frames(5, 30, lambda r: fx))
    _, frac_raw, _ = _check(load_vision_config(overrides=off), _frames(5, 30, lambda r: fx))
    assert frac_cal >= 0.98 and worst <= 5.0 and frac_raw < 0.5, (frac_cal, frac_raw)
