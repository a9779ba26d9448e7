"""The batched (strip) forms of the per-marker steps give what each marker gets alone."""

import numpy as np

from synth import Effects, random_pose, render
from wbrd_vision.chain import JointFilter
from wbrd_vision.detect import Segmenter, channel_medians

W, H, S = 640, 480, 700.0


def test_refine_many_equals_each_window_alone(cfg):
    """Windows side by side in one strip (tracking size and detection size, with the
    in-place soft centroid) give the same centroids as one window at a time, also for
    windows clipped by the image border, windows that overlap and empty windows."""
    rng = np.random.default_rng(5)
    seg = Segmenter(cfg)
    worst = 0.0
    compared = 0
    for _ in range(6):
        th, p = random_pose(rng, W, H, S, 1)
        img = render(p, th, 1, W, H, S, rng, Effects()).image
        seg.update_white_balance(img)
        seq = [cfg.palette.index(c) for c in cfg.colours]
        jitter = rng.normal(0.0, 2.0, p.shape)
        req = [(c, x, y) for c, (x, y) in zip(seq, (p + jitter).tolist())]
        req += [(seq[0], 3.0, 4.0), (seq[1], W - 2.0, H / 2), (seq[2], p[3, 0] + 5.0, p[3, 1])]
        for half, gap in ((33, 1), (14, 4), (14, 1)):
            many = seg.refine_many(img, req, half, gap=gap)
            alone = [seg.refine_many(img, [r], half, gap=gap)[0] for r in req]
            assert [a is None for a in many] == [a is None for a in alone]
            for a, b in zip(many, alone):
                if a is not None and b is not None:
                    worst = max(worst, float(np.max(np.abs(np.subtract(a, b)))))
                    compared += 1
    print(f"refine_many vs alone: {compared} centroids, worst difference {worst:.2e} px")
    assert compared >= 6 * 2 * 7
    assert worst < 1e-6


def test_channel_medians_is_np_median():
    rng = np.random.default_rng(1)
    for n in (1, 2, 3, 100, 2552, 2553):
        a = rng.integers(0, 256, (n, 7, 3)).astype(np.uint8)[:, ::2]
        assert np.array_equal(channel_medians(a), np.median(a.reshape(-1, 3), axis=0))


def _update_one(f, j, z, r):
    """The scalar Kalman step JointFilter.update_many vectorises (written out)."""
    if not (np.isfinite(z) and r > 0):
        return
    if not f.known[j]:
        f.x[j] = (z, 0.0)
        f.P[j] = np.diag([r, f.rate_var])
    else:
        P = f.P[j]
        k = P[:, 0] / (P[0, 0] + r)
        f.x[j] = f.x[j] + k * (z - f.x[j, 0])
        f.P[j] = P - np.outer(k, P[0, :])
    f.known[j] = True
    f.age[j] = 0


def test_joint_filter_update_many_equals_one_at_a_time(cfg):
    rng = np.random.default_rng(3)
    a, b = JointFilter(cfg), JointFilter(cfg)
    for _ in range(400):
        a.predict()
        b.predict()
        js = np.flatnonzero(rng.random(5) < 0.6)
        z = rng.normal(size=js.size)
        r = rng.random(js.size) * 1e-3
        if js.size and rng.random() < 0.2:
            z[0] = np.nan  # skipped
        for j, zz, rr in zip(js, z, r):
            _update_one(a, int(j), float(zz), float(rr))
        b.update_many(js, z, r)
        assert np.array_equal(a.x, b.x) and np.array_equal(a.P, b.P)
        assert np.array_equal(a.known, b.known) and np.array_equal(a.age, b.age)
