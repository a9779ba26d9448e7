"""From coloured centroids to joint angles: chain assignment, hidden-marker rebuild, atan2.

Paper Algorithm 1, lines 17-25, done as intended: the printed loop uses
``atan`` (folds link directions by 180 deg and divides by zero on vertical links) and an
off-by-one (theta_2 is always 0, theta_1 is an absolute angle and the last link is never
used). Here:

* absolute link angles ``T_i = atan2(v_i - v_{i-1}, u_i - u_{i-1})`` for link i from marker
  i-1 to marker i (markers 0..6 = rear tip, joint 1..5, front tip; image v points DOWN);
* joint angles ``theta_j = side * wrap(T_{j+1} - T_j)`` to (-pi, pi], j = 1..5.
  ``side = +1`` when the front (blue) end is right of the rear (orange) end, i.e. the camera
  sees the robot's right side as in the contract: then positive = next link pitches down =
  clockwise on screen. ``side = -1`` when the camera sees the other side (the robot walks
  toward image -u): the mirror image flips every angle.

Assignment uses only the image: the colour sequence read from the rear differs from the one
read from the front, and each hypothesis (blob -> chain position, or "hidden") is scored by
how well its marker distances fit the link lengths up to one common scale (px per m).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from functools import lru_cache
from typing import List, Optional, Tuple

import numpy as np

from .params import VisionConfig

N_MARKERS = 7


def wrap(a):
    """Wrap angles to (-pi, pi]."""
    a = np.asarray(a, dtype=float)
    out = np.mod(a + np.pi, 2.0 * np.pi) - np.pi
    return np.where(out == -np.pi, np.pi, out)


def link_angles(points: np.ndarray) -> np.ndarray:
    """T_i = atan2(dv, du) of the 6 links (NaN where an end is missing). points: (7, 2)."""
    d = np.diff(np.asarray(points, float), axis=0)
    return np.arctan2(d[:, 1], d[:, 0])


def joint_angles(points: np.ndarray, side: int) -> np.ndarray:
    """theta_j = side * wrap(T_{j+1} - T_j), NaN propagates from missing markers."""
    t = link_angles(points)
    return side * wrap(t[1:] - t[:-1])


def decide_side(
    points: np.ndarray, scale: float, lengths: np.ndarray, previous: Optional[int] = None
) -> Optional[int]:
    """+1 if the front end is right of the rear end in the image, -1 if left, None if unknown.

    Uses the rear (orange) and front (blue) tips if both are seen, else the first and last
    seen markers in chain order; keeps the previous decision when the chain is too folded
    (ends closer along u than a short link) to tell.
    """
    seen = np.flatnonzero(np.isfinite(points[:, 0]))
    if seen.size >= 2:
        du = points[seen[-1], 0] - points[seen[0], 0]
        need = 0.5 * scale * float(np.min(lengths))
        if abs(du) > need:
            return 1 if du > 0 else -1
    return previous


# ---------------------------------------------------------------------- hypotheses
@lru_cache(maxsize=256)
def _hypotheses(colour_seq: Tuple[int, ...], counts: Tuple[int, ...]) -> np.ndarray:
    """Every injective map chain position -> candidate (or -1 = hidden), per colour.

    Candidate indices are local to their colour; returns (H, 7) local indices.
    """
    per_colour = []
    for c, k in enumerate(counts):
        pos = [i for i, cc in enumerate(colour_seq) if cc == c]
        opts = []
        for choice in itertools.product(range(-1, k), repeat=len(pos)):
            used = [x for x in choice if x >= 0]
            if len(used) == len(set(used)):
                opts.append((pos, choice))
        per_colour.append(opts)
    rows = []
    for combo in itertools.product(*per_colour):
        row = [-1] * len(colour_seq)
        for pos, choice in combo:
            for p, x in zip(pos, choice):
                row[p] = x
        rows.append(row)
    arr = np.array(rows, dtype=np.int32)
    # fewest hidden first, so ties go to the fuller chain
    return arr[np.argsort((arr < 0).sum(axis=1), kind="stable")]


@lru_cache(maxsize=256)
def _tiers(colour_seq: Tuple[int, ...], counts: Tuple[int, ...]) -> Tuple[Tuple[int, np.ndarray], ...]:
    """The hypotheses of ``_hypotheses`` as global candidate indices (candidates sorted by
    colour, -1 = hidden), grouped by number of hidden markers: ((n_hidden, (H_n, 7)), ...)."""
    loc = _hypotheses(colour_seq, counts)
    offs = np.concatenate([[0], np.cumsum(counts)[:-1]])
    glob = np.where(loc >= 0, loc + offs[np.asarray(colour_seq)], -1)
    hidden = (loc < 0).sum(axis=1)
    tiers = tuple((int(n), glob[hidden == n]) for n in np.unique(hidden))
    for _, g in tiers:
        g.flags.writeable = False  # cached: shared by every caller
    return tiers


@dataclass
class ChainFit:
    points: np.ndarray  # (7, 2) work coordinates, NaN = hidden
    index: np.ndarray  # (7,) index into the candidate list, -1 = hidden
    scale: float  # px (or plane unit) per m
    cost: float
    residuals: np.ndarray = field(default_factory=lambda: np.full(6, np.nan))  # per link
    # other assignments that fit about as well (e.g. the palindromic interior G-M-G-M-G read
    # backwards when both end markers are hidden): (index, points, scale, residuals) each
    rivals: List[Tuple[np.ndarray, np.ndarray, float, np.ndarray]] = field(default_factory=list)


def fit_chain(
    xy: np.ndarray, colour: np.ndarray, cfg: VisionConfig, scale_prior: Optional[float], n_colours: int
) -> Optional[ChainFit]:
    """Best assignment of candidates (xy (N,2), colour ids (N,)) to the 7 chain positions.

    None when there is nothing to assign: fewer than two candidates, or no hypothesis with
    at least two seen markers (an all-hidden "chain" is never a fit).
    """
    xy = np.asarray(xy, float).reshape(-1, 2)
    if len(xy) < 2 or len(colour) != len(xy):
        return None
    palette = cfg.palette
    seq = tuple(palette.index(c) for c in cfg.colours)
    colour = np.asarray(colour, dtype=np.int64)
    order = np.argsort(colour, kind="stable")  # candidates grouped by colour
    counts = tuple(int(x) for x in np.bincount(colour, minlength=n_colours)[:n_colours])
    pts = np.asarray(xy, float).reshape(-1, 2)[order]
    lam = cfg.chain.missing_penalty
    best = None
    # tiers by number of hidden markers: cost >= missing_penalty * hidden, so once a tier has
    # a fit cheaper than the next tier's floor, no later tier can win
    for n, glob in _tiers(seq, counts):
        if best is not None and best.cost <= lam * n:
            break
        fit = _score(glob, pts, cfg, scale_prior)
        if fit is not None and (best is None or fit.cost < best.cost):
            best = fit
    if best is not None and np.count_nonzero(best.index >= 0) < 2:
        return None
    if best is not None:
        best.index = np.where(best.index >= 0, order[np.maximum(best.index, 0)], -1)
        best.rivals = [
            (np.where(i >= 0, order[np.maximum(i, 0)], -1), p, sc, r) for i, p, sc, r in best.rivals
        ]
    return best


def evaluate(
    index: np.ndarray, xy: np.ndarray, cfg: VisionConfig, scale_prior: Optional[float]
) -> Optional[ChainFit]:
    """Score one given assignment (tracking): None if its lengths do not fit."""
    return _score(np.asarray(index, dtype=np.int64)[None, :], xy, cfg, scale_prior)


def _score(
    glob: np.ndarray, xy: np.ndarray, cfg: VisionConfig, scale_prior: Optional[float]
) -> Optional[ChainFit]:
    """Cost of each hypothesis row; the best one whose gaps also fit, or None.

    cost = sum_links (d_i / (s L_i) - 1)^2 / sigma^2 + missing_penalty * hidden
           + (log(s / s_prior) / prior_sigma)^2,  s = sum d_i / sum L_i over seen links;
    a hypothesis with any seen link off by more than length_tol is rejected.
    """
    ch = cfg.chain
    L = cfg.link_lengths
    pad = np.vstack([np.asarray(xy, float).reshape(-1, 2), [[np.nan, np.nan]]])
    with np.errstate(invalid="ignore", divide="ignore"):
        pts = pad[glob]  # (H, 7, 2), -1 -> NaN row
        d = pts[:, 1:] - pts[:, :-1]
        dist = np.sqrt(d[..., 0] ** 2 + d[..., 1] ** 2)  # (H, 6), NaN where an end is hidden
        present = dist == dist
        dist0 = np.where(present, dist, 0.0)
        sum_l = present @ L
        s = dist0.sum(axis=1) / sum_l
        if scale_prior is not None:
            s[sum_l == 0] = scale_prior
        e = dist0 / (s[:, None] * L) - present
        cost = (e * e).sum(axis=1) * (1.0 / ch.length_sigma**2) + ch.missing_penalty * (glob < 0).sum(axis=1)
        bad = (np.abs(e) > ch.length_tol).any(axis=1) | ~(s > 0)
        if scale_prior is not None:
            ls = np.log(s / scale_prior)
            cost += (ls / ch.scale_prior_sigma) ** 2
            bad |= np.abs(ls) > np.log(2.5)
    cost[bad] = np.inf
    best = np.argsort(cost, kind="stable")[:32] if len(cost) > 1 else np.zeros(1, int)
    fit = None
    for h in best:
        if not np.isfinite(cost[h]):
            break
        if fit is not None and cost[h] > fit.cost + ch.ambiguity_margin:
            break
        if _gaps_fit(pts[h], s[h], L, ch.length_tol):
            res = np.where(present[h], e[h], np.nan)
            if fit is None:
                fit = ChainFit(
                    points=pts[h].copy(),
                    index=glob[h].copy(),
                    scale=float(s[h]),
                    cost=float(cost[h]),
                    residuals=res,
                )
            elif not np.array_equal(glob[h] >= 0, fit.index >= 0) or np.any(glob[h] != fit.index):
                if (glob[h] < 0).sum() == (fit.index < 0).sum():
                    fit.rivals.append((glob[h].copy(), pts[h].copy(), float(s[h]), res))
    return fit


def _gaps_fit(pts: np.ndarray, s: float, L: np.ndarray, tol: float) -> bool:
    """Seen markers around hidden ones must be within reach of the hidden links."""
    seen = np.flatnonzero(np.isfinite(pts[:, 0]))
    for a, b in zip(seen[:-1], seen[1:]):
        if b - a > 1:
            reach = s * L[a:b].sum() * (1.0 + tol)
            if np.hypot(*(pts[b] - pts[a])) > reach:
                return False
    return True


# ---------------------------------------------------------------------- rebuild
def circle_intersections(p0, r0, p1, r1, tol: float = 0.0):
    """The two intersections of circles (p0, r0) and (p1, r1) (equal if tangent).

    Distances up to (r0 + r1) (1 + tol) are treated as tangent (noise on a straight chain);
    beyond that, or for nested circles, None.
    """
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    dv = p1 - p0
    d = float(np.hypot(*dv))
    if d < 1e-9 or d > (r0 + r1) * (1.0 + tol) or d < abs(r0 - r1):
        return None
    a = (r0 * r0 - r1 * r1 + d * d) / (2.0 * d)
    h2 = r0 * r0 - a * a
    h = np.sqrt(h2) if h2 > 0 else 0.0
    ex = dv / d
    ey = np.array([-ex[1], ex[0]])
    base = p0 + a * ex
    return base + h * ey, base - h * ey


class JointFilter:
    """Constant-velocity Kalman filter of each joint angle over frames: state (theta, rate)
    in rad and rad/frame, white acceleration of ``chain.rebuild_accel_deg`` per frame^2; a
    joint not measured for ``chain.rebuild_max_age`` frames is forgotten. It is the prior
    that picks the branch of a rebuilt marker (``rebuild_joint``, with the frame's hint when
    there is one); it does not carry the sign through the straight pose (``in_straight_zone``)."""

    def __init__(self, cfg: VisionConfig):
        ch = cfg.chain
        q = np.radians(float(ch.rebuild_accel_deg))
        self.Q = q * q * np.array([[0.25, 0.5], [0.5, 1.0]])
        self.rate_var = np.radians(float(ch.rebuild_rate_deg)) ** 2
        self.max_age = int(ch.rebuild_max_age)
        self.reset()

    def reset(self) -> None:
        self.x = np.zeros((5, 2))
        self.P = _EYES.copy()
        self.known = np.zeros(5, bool)
        self.age = np.full(5, 10**6)

    def copy(self) -> JointFilter:
        other = object.__new__(JointFilter)
        other.__dict__.update(
            {k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in self.__dict__.items()}
        )
        return other

    def predict(self) -> None:
        """One frame ahead."""
        self.x = self.x @ _F.T
        self.P = _F @ self.P @ _F.T + self.Q
        self.age += 1
        self.known &= self.age <= self.max_age

    def prior(self, j: int) -> Optional[Tuple[float, float]]:
        """(mean, variance) of joint j's angle now, rad; None if unknown."""
        return (float(self.x[j, 0]), float(self.P[j, 0, 0])) if self.known[j] else None

    def update(self, j: int, z: float, r: float) -> None:
        """Fuse a measurement z (rad) of joint j's angle with variance r (rad^2)."""
        self.update_many(np.array([j]), np.array([z], float), np.array([r], float))

    def update_many(self, js: np.ndarray, z: np.ndarray, r: np.ndarray) -> None:
        """``update`` for distinct joints js at once (z, r per joint)."""
        ok = np.isfinite(z) & (r > 0)
        if not ok.all():
            js, z, r = js[ok], z[ok], r[ok]
        new = ~self.known[js]
        if new.any():
            jn = js[new]
            self.x[jn, 0], self.x[jn, 1] = z[new], 0.0
            self.P[jn] = 0.0
            self.P[jn, 0, 0], self.P[jn, 1, 1] = r[new], self.rate_var
            js_old = ~new
            jo, zo, ro = js[js_old], z[js_old], r[js_old]
        else:
            jo, zo, ro = js, z, r
        if jo.size:
            P = self.P[jo]
            k = P[:, :, 0] / (P[:, 0, 0] + ro)[:, None]
            self.x[jo] = self.x[jo] + k * (zo - self.x[jo, 0])[:, None]
            self.P[jo] = P - k[:, :, None] * P[:, None, 0, :]
        self.known[js] = True
        self.age[js] = 0

    def restart(self, j: int, z: float, r: float) -> None:
        """Start joint j afresh from a measurement z (rad) of variance r, rate unknown."""
        self.known[j] = False
        self.update(j, z, r)

    def fuse_posterior(self, j: int, theta: float, var: float, prior: Tuple[float, float]) -> None:
        """Take a posterior (theta, var) that already includes this frame's prior: the
        measurement it amounts to, 1/r = 1/var - 1/prior_var (none if it adds nothing)."""
        info = 1.0 / var - 1.0 / prior[1]
        if info <= 1e-12:
            self.age[j] = 0  # no new information, but it was looked at: keep the filter
            return
        r = 1.0 / info
        self.update(j, r * (theta / var - prior[0] / prior[1]), r)


_EYES = np.tile(np.eye(2), (5, 1, 1))
_F = np.array([[1.0, 1.0], [0.0, 1.0]])  # constant velocity, one frame
_GRID_STEP = np.radians(0.05)


def fuse_gaussians(
    a: Optional[Tuple[float, float]], b: Optional[Tuple[float, float]]
) -> Optional[Tuple[float, float]]:
    """The product of two independent Gaussian beliefs (mean, variance) of one angle; either
    may be None (then the other is the result)."""
    if a is None or b is None:
        return a if b is None else b
    var = 1.0 / (1.0 / a[1] + 1.0 / b[1])
    return var * (a[0] / a[1] + b[0] / b[1]), var


def _chord_var(r0: float, r1: float, rel_scale_sigma: float, centroid_sigma: float) -> float:
    """Variance of the seen distance between a hidden marker's two neighbours: both
    centroids, and the scale, 2 sigma_c^2 + (rel_scale_sigma (r0 + r1))^2."""
    return 2.0 * centroid_sigma**2 + (rel_scale_sigma * (r0 + r1)) ** 2


def in_straight_zone(
    points: np.ndarray, k: int, scale: float, cfg: VisionConfig, rel_scale_sigma: float, centroid_sigma: float
) -> bool:
    """Whether hidden interior marker k's neighbours are as far apart as the straight pose
    puts them, r0 + r1 - d < z sigma_d (z = ``chain.rebuild_zero_sigma``, sigma_d the chord
    noise of :func:`rebuild_joint`); near theta = 0, d ~ r0 + r1 - r0 r1 theta^2 / (2 (r0 +
    r1)), so that is |theta| < sqrt(2 (r0 + r1) z sigma_d / (r0 r1)). There the chord cannot
    tell the joint's sign; the filter could carry it only by extrapolating the joint's rate
    through zero unseen: under acceleration a confident guess that can land on the mirror
    branch (off by twice the angle; up to 109 deg measured on accelerating motions), so the
    pipeline takes the filter's sign as lost and relies on the hint (the controller's
    reference), if any."""
    L = cfg.link_lengths
    r0, r1 = scale * L[k - 1], scale * L[k]
    d = float(np.hypot(*(np.asarray(points[k + 1], float) - np.asarray(points[k - 1], float))))
    sd = math.sqrt(_chord_var(r0, r1, rel_scale_sigma, centroid_sigma))
    return r0 + r1 - d < float(cfg.chain.rebuild_zero_sigma) * sd


def rebuild_joint(
    points: np.ndarray,
    k: int,
    scale: float,
    cfg: VisionConfig,
    rel_scale_sigma: float,
    centroid_sigma: float,
    side: Optional[int],
    prior: Optional[Tuple[float, float]],
) -> Tuple[Optional[np.ndarray], float, float]:
    """Rebuild hidden interior marker k (1..5) from markers k-1, k+1, the link lengths and
    joint k's prior (``JointFilter``). Returns (point or None, angle rad, sigma rad).

    Two-circle intersection as a 1-D estimate: with links r0 = s L_{k-1}, r1 = s L_k and
    joint angle theta, the neighbours are ``d(theta) = sqrt(r0^2 + r1^2 + 2 r0 r1 cos theta)``
    apart. The two intersections (+-theta, mirror images across the chord) are the two
    minima of ``(d(theta) - d_seen)^2 / sigma_d^2``; adding ``(theta - mu)^2 / var`` of the
    prior picks the branch (near the straight pose, where d hardly changes with theta, the
    pipeline calls this once the chord entered ``in_straight_zone`` only with a hint as prior).
    The MAP on a 0.05 deg grid over the joint's range is the angle; sigma is the posterior's
    RMS spread about it, which is large when the prior cannot tell the branches apart.
    sigma_d^2 = 2 sigma_c^2 + (rel_scale_sigma (r0 + r1))^2 (both neighbours' centroids,
    the scale). The marker is placed so that the triangle k-1, k, k+1 has angle theta at k
    and spans the seen chord exactly.
    """
    L = cfg.link_lengths
    r0, r1 = scale * L[k - 1], scale * L[k]
    a, b = np.asarray(points[k - 1], float), np.asarray(points[k + 1], float)
    chord = b - a
    d = float(np.hypot(*chord))
    slack = 3.0 * (rel_scale_sigma * (r0 + r1) + np.sqrt(2.0) * centroid_sigma)
    if side is None or prior is None or d > r0 + r1 + slack or d < abs(r0 - r1) - slack:
        return None, float("nan"), float("inf")
    j = k - 1
    grid = np.arange(cfg.lower[j] - 0.05, cfg.upper[j] + 0.05, _GRID_STEP)
    dm = np.sqrt(r0 * r0 + r1 * r1 + 2.0 * r0 * r1 * np.cos(grid))
    var_d = _chord_var(r0, r1, rel_scale_sigma, centroid_sigma)
    mu, var = prior
    cost = (grid - mu) ** 2 / var + (dm - d) ** 2 / var_d
    i = int(np.argmin(cost))
    theta = float(grid[i])
    w = np.exp(-0.5 * (cost - cost[i]))
    sigma = float(np.sqrt(np.sum(w * (grid - theta) ** 2) / np.sum(w) + _GRID_STEP**2 / 12.0))
    # the triangle with turn theta at k: link k-1 leaves the chord at beta
    d_model = float(dm[i])
    for sgn in (1.0, -1.0):
        t = sgn * theta
        beta = np.arctan2(r1 * np.sin(t), r0 + r1 * np.cos(t))
        ang = np.arctan2(chord[1], chord[0]) - beta
        p = a + (d / d_model) * r0 * np.array([np.cos(ang), np.sin(ang)])
        trial = np.asarray(points, float).copy()
        trial[k] = p
        if abs(float(joint_angles(trial, side)[j]) - theta) < 1e-6:
            return p, theta, sigma
    return None, float("nan"), float("inf")
