"""The marker pipeline: one RGB frame in, five joint angles (NaN = not trusted) out.

Paper Algorithm 1 done as intended (see wbrd_vision.detect and wbrd_vision.chain for what
differs from the printed algorithm and why). Per frame:

1. **Tracking** (after a good frame): each marker is searched in a small window around its
   last position (``tracking.window_factor`` x marker diameter); the previous chain
   assignment is kept and only re-checked against the link lengths.
2. **Full frame** (first frame, tracking lost, a tracked assignment that no longer fits, or
   every ``tracking.reacquire_every`` frames while a marker is missing, at once when another
   marker goes missing): HSV detection on a
   downscaled frame, refinement at full resolution, blob rejection, chain assignment.
3. Undistortion of the 7 centroids and the optional plane homography (wbrd_vision.calibration).
4. A single hidden interior marker is rebuilt from its two neighbours and the link lengths
   (two-circle intersection, wbrd_vision.chain.rebuild_joint). The branch is picked by a
   Gaussian prior on the joint: the frame's ``hint`` (the controller's reference moved on to
   the frame, sigma ``chain.hint_sigma_deg``; the issue's "gait's reference" choice) times
   the joint's constant-velocity filter (chain.JointFilter, fed by every frame's angles)
   while the filter's sign is trusted. Near the straight pose the intersection cannot tell the
   joint's sign: once the chord is in that zone (chain.in_straight_zone) the filter's sign
   counts as lost until the marker is seen again, and without a hint the joint stays NaN
   (carrying it through zero on the filter's rate landed on the mirror branch under
   acceleration). Its joints are also NaN if the predicted 3-sigma error exceeds
   ``chain.rebuild_max_err_deg``; ``Measurement.rebuilt`` flags the markers rebuilt (the
   camera node reports them in diagnostics).
5. ``theta_j = side * wrap(T_{j+1} - T_j) - zero_offset_j``; a joint is valid only if both of
   its links are seen (or rebuilt) and fit the link lengths.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from statistics import median
from typing import List, Optional, Tuple

import numpy as np

from . import calibration as calib_mod
from .chain import (
    N_MARKERS,
    ChainFit,
    JointFilter,
    decide_side,
    evaluate,
    fit_chain,
    fuse_gaussians,
    in_straight_zone,
    joint_angles,
    rebuild_joint,
)
from .detect import Blob, Segmenter, fit_partial, reject_by_area
from .params import VisionConfig


class SearchKind(str, Enum):
    """How a frame's markers were found: the whole frame, or windows around the predicted
    positions (tracking)."""

    FULL = "full"
    TRACK = "track"


@dataclass
class Measurement:
    angles: np.ndarray  # (5,) rad, contract sign, NaN = invalid
    points: np.ndarray  # (7,) x 2 image px (NaN = not seen; rebuilt ones included)
    rebuilt: np.ndarray  # (7,) bool
    side: Optional[int]  # +1 camera sees the robot's right side, -1 the left, None unknown
    scale: float  # work units per m (px/m without homography)
    search: SearchKind  # how the markers were found this frame
    blobs: List[Blob] = field(default_factory=list)
    reason: str = ""  # why joints are NaN ("" = none is), for diagnostics
    arc: np.ndarray = field(default_factory=lambda: np.zeros(N_MARKERS, bool))  # rim-fitted centres

    @property
    def valid(self) -> np.ndarray:
        return np.isfinite(self.angles)

    @property
    def seen(self) -> np.ndarray:
        return np.isfinite(self.points[:, 0]) & ~self.rebuilt


def check_image(rgb) -> np.ndarray:
    """A clear error for anything that is not an HxWx3 uint8 image."""
    if not isinstance(rgb, np.ndarray) or rgb.dtype != np.uint8 or rgb.ndim != 3 or rgb.shape[2] != 3:
        desc = getattr(rgb, "shape", type(rgb).__name__)
        raise ValueError(f"expected an HxWx3 uint8 RGB image, got {desc} {getattr(rgb, 'dtype', '')}")
    if rgb.shape[0] < 16 or rgb.shape[1] < 16:
        raise ValueError(f"image too small: {rgb.shape[1]}x{rgb.shape[0]}")
    return rgb


def agreement(fit: ChainFit) -> tuple[Optional[ChainFit], str]:
    """Several assignments fit equally well and history cannot tell them apart: keep only
    the chain positions on which all of them agree (same candidate), hide the others, so
    the joints the ambiguity does not touch stay valid (issue 13). Returns (fit or None,
    reason)."""
    options = [fit.index] + [r[0] for r in fit.rivals]
    same = np.all([o == fit.index for o in options], axis=0) & (fit.index >= 0)
    differ = [str(k) for k in np.flatnonzero(~same & np.any([o >= 0 for o in options], axis=0))]
    reason = f"ambiguous markers: {','.join(differ)}"
    if np.count_nonzero(same) < 2:
        return None, reason
    pts = fit.points.copy()
    pts[~same] = np.nan
    res = fit.residuals.copy()
    res[~(same[1:] & same[:-1])] = np.nan
    return ChainFit(
        points=pts, index=np.where(same, fit.index, -1), scale=fit.scale, cost=fit.cost, residuals=res
    ), reason


class MarkerPipeline:
    """Stateful (tracking, continuity) marker pipeline. ``process(rgb)`` per frame."""

    def __init__(self, cfg: VisionConfig, tracking: Optional[bool] = None):
        self.cfg = cfg
        self.seg = Segmenter(cfg)
        pal = cfg.palette
        self.seq = np.array([pal.index(c) for c in cfg.colours])
        self.tracking = bool(cfg.tracking.enabled) if tracking is None else tracking
        self._per_colour = np.bincount(self.seq, minlength=len(pal)).tolist()  # markers per colour
        self._l_mean = float(np.mean(cfg.link_lengths))
        self._l_min = float(np.min(cfg.link_lengths))
        self.joints = JointFilter(cfg)  # joint angles over frames (rebuild prior)
        self._hint: Optional[np.ndarray] = None  # this frame's hint, raw angles (process)
        self.reset()

    def reset(self) -> None:
        self.last_img = np.full((N_MARKERS, 2), np.nan)
        self.vel = np.zeros((N_MARKERS, 2))  # px/frame, for the tracking windows
        self.age = np.full(N_MARKERS, 10**6)
        self.joints.reset()
        # per joint: its sign is known (seen since its hidden marker's chord was last in the
        # straight zone, chain.in_straight_zone)
        self.branch_ok = np.zeros(5, bool)
        self.ref_area: Optional[float] = None
        self.scale: Optional[float] = None
        self.side: Optional[int] = None
        self.since_full = 0
        self._incomplete_full = 0
        self._full_seen = np.ones(N_MARKERS, bool)  # markers the last full search found
        self._track_ok = False
        self.frames = 0
        self.full_frames = 0

    # ------------------------------------------------------------------ API
    def process(self, rgb, hint=None) -> Measurement:
        """The measurement of one frame. Never raises: an unusable image (not HxWx3 uint8, too
        small) or an error inside a stage gives all-NaN angles with ``reason`` saying why, and
        the tracker starts afresh on the next frame.

        ``hint``: optional (5,) joint angles (rad, the published convention; NaN = none for that
        joint) where the joints are expected in this frame, e.g. the controller's reference
        extrapolated to the capture time. It is used only when a hidden marker is rebuilt, as a
        Gaussian prior of sigma ``chain.hint_sigma_deg`` on the rebuilt joint (see _finish)."""
        self._hint = None
        if hint is not None:
            h = np.asarray(hint, float)
            if h.shape == (5,) and np.isfinite(h).any():
                self._hint = h + self.cfg.calibration.zero_offsets  # the raw angles the chain uses
        try:
            check_image(rgb)
        except ValueError as exc:
            self._lose()
            return self._nan(f"bad image: {exc}")
        try:
            m = self._process(rgb)
        except Exception as exc:  # noqa: BLE001 - a frame must never take the caller down
            self.reset()
            return self._nan(f"internal error: {type(exc).__name__}: {exc}")
        if m.reason and self.seg.lighting:  # said, not silently half-valid
            m.reason += f"; lighting out of range: {self.seg.lighting}"
        return m

    def _nan(self, reason: str) -> Measurement:
        return Measurement(
            np.full(5, np.nan),
            np.full((N_MARKERS, 2), np.nan),
            np.zeros(N_MARKERS, bool),
            self.side,
            float("nan"),
            SearchKind.FULL,
            [],
            reason,
        )

    def _lose(self) -> None:
        """No usable frame: tracking must search the next frame in full."""
        self.age += 1
        self._track_ok = False
        self.joints.predict()

    def _process(self, rgb: np.ndarray) -> Measurement:
        self.frames += 1
        if not (self.tracking and self._track_ok):
            self.seg.downscale(rgb)  # a full search follows (see Segmenter.downscale)
        self.seg.update_white_balance(rgb)
        m = None
        if self.tracking and self._track_ok:
            before = self._snapshot()
            m = self._track(rgb)
            if (
                m is not None
                and not np.all(m.seen)
                and (
                    self._incomplete_full == 0
                    or self.since_full >= int(self.cfg.tracking.reacquire_every)
                    or np.any(~m.seen & self._full_seen)
                )
            ):
                # a marker left its window (fast motion) or is hidden: search the same frame in
                # full; while full searches keep missing it too (occlusion), only every N frames
                # (but at once when another marker, one the last full search found, goes missing)
                tracked = self._snapshot()
                self._restore(before)
                self.full_frames += 1
                full = self._full(rgb)
                self._incomplete_full = 0 if np.all(full.seen) else self._incomplete_full + 1
                if full.seen.sum() < m.seen.sum():
                    self._restore(tracked)
                else:
                    m = full
                self._full_seen = full.seen.copy()
        if m is None:
            self.full_frames += 1
            m = self._full(rgb)
            self._incomplete_full = 0 if np.all(m.seen) else self._incomplete_full + 1
            self._full_seen = m.seen.copy()
        return m

    def _snapshot(self):
        return {
            k: (v.copy() if isinstance(v, (np.ndarray, JointFilter)) else v)
            for k, v in self.__dict__.items()
            if k in self._STATE
        }

    def _restore(self, saved) -> None:
        self.__dict__.update(saved)

    _STATE = (
        "last_img",
        "vel",
        "age",
        "joints",
        "ref_area",
        "scale",
        "side",
        "since_full",
        "_track_ok",
        "_incomplete_full",
    )

    # ------------------------------------------------------------------ stages
    def _diameter(self, width: int) -> float:
        if self.ref_area is not None:
            return 2.0 * np.sqrt(self.ref_area / np.pi)
        return self.seg.expected_diameter(width)

    def _full(self, rgb: np.ndarray) -> Measurement:
        self.since_full = 0
        blobs = self.seg.detect(rgb, self.ref_area)
        ref = reject_by_area(blobs, self.ref_area, self.cfg)
        if self.ref_area is None and ref is not None:
            # first frame: a median over clutter could be off; re-check against the areas of
            # the most disc-like set (the median of the accepted ones)
            ok = [b for b in blobs if not b.reason]
            ref = float(median([b.area for b in ok])) if ok else ref
        fit_partial(self.seg, rgb, blobs, ref)
        cands = [b for b in blobs if not b.reason]
        # keep the best few per colour (area closest to the reference)
        extra = int(self.cfg.blobs.max_per_colour_extra)
        kept: List[Blob] = []
        for c in range(len(self.cfg.palette)):
            group = [b for b in cands if b.colour == c]
            if ref:
                group.sort(key=lambda b: abs(np.log(b.area / ref)))
            limit = self._per_colour[c] + extra
            for b in group[limit:]:
                b.reason = "surplus"
            kept.extend(group[:limit])
        xy = np.array([[b.x, b.y] for b in kept]).reshape(-1, 2)
        col = np.array([b.colour for b in kept], dtype=int)
        work = calib_mod.to_work(xy, self.cfg.calibration) if len(xy) else xy
        fit = fit_chain(work, col, self.cfg, self._scale_prior(ref), len(self.cfg.palette))
        reason = ""
        if fit is None:
            reason = "no chain: " + ("no marker blobs" if not kept else f"{len(kept)} blobs fit no chain")
        elif fit.rivals:
            resolved = self._resolve(fit, xy)
            if resolved is None:
                fit, reason = agreement(fit)
            else:
                fit = resolved
        return self._finish(fit, xy, kept, blobs, SearchKind.FULL, ref, reason)

    def _track(self, rgb: np.ndarray) -> Optional[Measurement]:
        self.since_full += 1
        h, w = rgb.shape[:2]
        d = self._diameter(w)
        half = max(4, int(round(self.cfg.tracking.window_factor * d)))
        ref = self.ref_area
        area_range = (0.3 * ref, 3.0 * ref) if ref else None
        blobs: List[Blob] = []
        index = np.full(N_MARKERS, -1)
        max_age = int(self.cfg.tracking.reacquire_every)
        want = np.flatnonzero((self.age <= max_age) & np.isfinite(self.last_img[:, 0]))
        guess = self.last_img[want] + self.vel[want] * (self.age[want, None] + 1)  # constant velocity
        found = self.seg.refine_many(
            rgb, [(int(self.seq[p]), x, y) for p, (x, y) in zip(want, guess.tolist())], half, area_range
        )
        for p, r in zip(want.tolist(), found):
            if r is not None:
                blobs.append(Blob(int(self.seq[p]), r[0], r[1], r[2]))
                index[p] = len(blobs) - 1
        reject_by_area(blobs, ref, self.cfg)
        fit_partial(self.seg, rgb, blobs, ref)
        for p in range(N_MARKERS):
            if index[p] >= 0 and blobs[index[p]].reason:
                index[p] = -1
        if np.count_nonzero(index >= 0) < 5:
            return None
        xy = np.array([[b.x, b.y] for b in blobs]).reshape(-1, 2)
        work = calib_mod.to_work(xy, self.cfg.calibration)
        fit = evaluate(index, work, self.cfg, self._scale_prior(ref))
        if fit is None:
            return None
        return self._finish(fit, xy, blobs, blobs, SearchKind.TRACK, ref)

    def _resolve(self, fit: ChainFit, xy: np.ndarray) -> Optional[ChainFit]:
        """Several assignments fit equally well: take the one closest to the last known
        marker positions, if that is clear; otherwise none (all joints NaN)."""
        known = (self.age <= int(self.cfg.tracking.reacquire_every)) & np.isfinite(self.last_img[:, 0])
        options = [(fit.index, fit.points, fit.scale, fit.residuals)] + fit.rivals
        if not np.any(known):
            return None
        dists = []
        for index, *_ in options:
            p = np.full((N_MARKERS, 2), np.nan)
            p[index >= 0] = xy[index[index >= 0]]
            both = known & (index >= 0)
            dists.append(
                float(np.mean(np.hypot(*(p[both] - self.last_img[both]).T))) if np.any(both) else np.inf
            )
        order = np.argsort(dists)
        d0 = dists[order[0]]
        d1 = dists[order[1]] if len(order) > 1 else np.inf
        if not np.isfinite(d0) or d0 > 0.5 * d1:
            return None
        index, pts, scale, res = options[order[0]]
        return ChainFit(points=pts, index=index, scale=scale, cost=fit.cost, residuals=res)

    def _hint_prior(self, j: int) -> Optional[Tuple[float, float]]:
        """(mean, variance) of joint j from this frame's hint (raw angles, rad), or None."""
        h = self._hint
        if h is None or not np.isfinite(h[j]):
            return None
        return float(h[j]), float(np.radians(self.cfg.chain.hint_sigma_deg)) ** 2

    def _scale_prior(self, ref_area: Optional[float]) -> Optional[float]:
        if self.scale is not None:
            return self.scale
        if self.cfg.calibration.homography is not None:
            return 1.0
        if ref_area:
            return float(np.sqrt(ref_area / np.pi) / self.cfg.marker_radius)
        return None

    def _finish(
        self,
        fit: Optional[ChainFit],
        xy: np.ndarray,
        cands: List[Blob],
        blobs: List[Blob],
        search: SearchKind,
        ref: Optional[float],
        reason: str = "",
    ) -> Measurement:
        cfg = self.cfg
        nan5 = np.full(5, np.nan)
        self.age += 1
        if fit is None:
            self._track_ok = False
            self.joints.predict()
            if self.age.min() > 50:  # long lost: forget the scale prior too
                self.scale = None
            return Measurement(
                nan5,
                np.full((N_MARKERS, 2), np.nan),
                np.zeros(N_MARKERS, bool),
                self.side,
                float("nan"),
                search,
                blobs,
                reason or "no chain",
            )
        pts_img = np.full((N_MARKERS, 2), np.nan)
        seen = fit.index >= 0
        pts_img[seen] = xy[fit.index[seen]]
        work = fit.points.copy()
        side = decide_side(work, fit.scale, cfg.link_lengths, self.side)
        rebuilt = np.zeros(N_MARKERS, bool)
        # ---- rebuild a single hidden interior marker
        self.joints.predict()
        cs = rel = 0.0
        if side is not None:
            # noise model from this frame's own link residuals: per-link relative error
            # e_i ~ sqrt(2) sigma_c / (s L) along the link; floors from config
            res = fit.residuals[np.isfinite(fit.residuals)]
            n_links = max(res.size, 1)
            px = 1.0
            if cfg.calibration.homography is not None:
                near = pts_img[np.flatnonzero(seen)[0]] if np.any(seen) else np.zeros(2)
                px = calib_mod.work_units_per_px(cfg.calibration, near)
            lbar = fit.scale * self._l_mean
            rms = float(np.sqrt(np.sum(res**2) / max(res.size - 1, 1))) if res.size >= 2 else 0.0
            cs = max(rms * lbar / np.sqrt(2.0), cfg.chain.centroid_sigma_px * px)
            rel = max(rms, np.sqrt(2.0) * cs / lbar) / np.sqrt(n_links)
        rebuilt_sigma = np.full(5, np.nan)
        prior_used = np.zeros(5, bool)  # joints whose filter already took this frame
        if cfg.chain.rebuild and side is not None:
            area = np.full(N_MARKERS, np.nan)
            area[seen] = [
                np.inf if cands[i].arc else cands[i].area for i in fit.index[seen]
            ]  # rim fit: unbiased
            full = area >= cfg.chain.rebuild_neighbour_area * (ref or np.nanmedian(area))
            for k in range(1, N_MARKERS - 1):
                if seen[k] or not (seen[k - 1] and seen[k + 1]):
                    continue
                if not (full[k - 1] and full[k + 1]):
                    continue  # a partly hidden neighbour's centroid is biased; the rebuild amplifies it
                if k >= 2 and rebuilt[k - 2]:
                    continue  # joint k-1 would rest on two rebuilt markers: errors add up
                j = k - 1
                if in_straight_zone(work, k, fit.scale, cfg, rel, cs):
                    self.branch_ok[j] = False  # the filter's sign is lost until the marker shows
                own = self.joints.prior(j) if self.branch_ok[j] else None
                prior = fuse_gaussians(own, self._hint_prior(j))
                if prior is None:
                    continue
                p, theta, sigma = rebuild_joint(work, k, fit.scale, cfg, rel, cs, side, prior)
                if p is not None:
                    # the posterior as the filter's measurement of the hidden joint (even when
                    # too uncertain to publish: it keeps the filter from drifting); without a
                    # trusted filter prior (the hint alone) the joint's filter starts from it
                    if own is not None:
                        self.joints.fuse_posterior(j, theta, sigma**2, own)
                    else:
                        self.joints.restart(j, theta, sigma**2)
                    prior_used[j] = True
                if p is not None and 3.0 * np.degrees(sigma) <= cfg.chain.rebuild_max_err_deg:
                    work[k] = p
                    rebuilt[k] = True
                    rebuilt_sigma[k - 1] = sigma
                    pts_img[k] = calib_mod.from_work(p[None, :], cfg.calibration)[0]
        if side is None:
            angles = nan5
            raw = nan5
        else:
            raw = joint_angles(work, side)
            angles = raw - cfg.calibration.zero_offsets
            direct = np.isfinite(raw) & ~(rebuilt[:-2] | rebuilt[1:-1] | rebuilt[2:])
            self.branch_ok[direct] = True  # markers j, j+1, j+2 seen: joint j's sign known
            # the filter: seen joints with the centroid noise, rebuilt ones with their spread
            sig_seen = 2.0 * cs / (fit.scale * self._l_min)
            js = np.flatnonzero(np.isfinite(raw) & ~prior_used)
            mid = rebuilt[js + 1]  # markers j, j+1, j+2 make joint j
            sig = np.where(mid, rebuilt_sigma[js], sig_seen)
            beside = (rebuilt[js] | rebuilt[js + 2]) & ~mid
            if beside.any():
                sig[beside] = 3.0 * float(np.nanmax(rebuilt_sigma))  # beside a rebuilt marker
            self.joints.update_many(js, raw[js], np.maximum(sig, 1e-4) ** 2)
        # ---- state for the next frame
        have = np.isfinite(work[:, 0])
        upd = have & np.isfinite(pts_img[:, 0])
        if search is not SearchKind.TRACK:
            self.vel[:] = 0.0  # a full-frame search may have jumped: no motion model across it
        step = upd & (self.age <= 1) & np.isfinite(self.last_img[:, 0]) & (search is SearchKind.TRACK)
        self.vel[step] = 0.5 * self.vel[step] + 0.5 * (pts_img[step] - self.last_img[step]) / np.maximum(
            self.age[step, None], 1
        )
        self.vel[~upd] *= 0.5
        self.last_img[upd] = pts_img[upd]
        self.age[have] = 0
        areas = [cands[i].area for i in fit.index[seen] if not cands[i].arc]
        if areas:
            a = float(median(areas))
            self.ref_area = a if self.ref_area is None else 0.7 * self.ref_area + 0.3 * a
        self.scale = fit.scale
        self.side = side
        self._track_ok = int(np.count_nonzero(seen)) >= 4
        arc = np.zeros(N_MARKERS, bool)
        arc[seen] = [cands[i].arc for i in fit.index[seen]]
        if not reason and not np.all(np.isfinite(angles)):
            missing = [str(k) for k in range(N_MARKERS) if not np.isfinite(work[k, 0])]
            reason = (
                "side unknown"
                if side is None
                else f"markers not seen: {','.join(missing)}"
                if missing
                else "joint not trusted"
            )
        return Measurement(angles, pts_img, rebuilt, side, fit.scale, search, blobs, reason, arc)
