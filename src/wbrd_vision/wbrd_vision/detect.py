"""Marker blobs: HSV thresholds, morphological clean-up, connected components, sub-pixel
centroids, rejection of blobs that are too small/large, not disc-like or of ambiguous colour.

This replaces lines 2-16 of the paper's Algorithm 1 (RGB rules, imclose/imopen,
DetectCentroids). Differences, and why:

* HSV instead of RGB rules: a hue window plus minimum saturation and value accepts the
  marker colours under dim light, a black-level offset and flare, and rejects dark clutter
  (the paper's green rule ``B < 60 and R < 128`` accepts every dark pixel).
* Opening then closing on every colour mask (the paper closes one mask and opens the other).
* Every colour gets its own mask and its own components, so the colour of each centroid is
  known: the chain order then follows from the asymmetric colour sequence (wbrd_vision.chain)
  instead of the order in which components happen to be labelled.
* Speed: detection runs once per frame on an image downscaled by an integer factor chosen so
  markers stay >= ``detect_min_diameter_px``; each blob's centroid is then refined at full
  resolution in a small window (the same routine the tracker uses).

Colour robustness (issue 13). A warm white balance on a warm-grey floor makes the floor
itself "orange" (saturation above ``s_min`` in the orange hue window): markers then merge
into the background. Two defences, both before any HSV test:

* **White balance** ``g = g_cal * g_auto`` applied per channel through one look-up table:
  ``g_cal`` (``calibration.white_balance``) is what ``wbrd_calibrate white`` measures on a
  reference frame of the empty floor (it makes the floor grey); ``g_auto``
  (``hsv.auto_white_balance``) is a grey-world estimate per frame: the per-channel median of a
  sparse pixel grid (the floor dominates any frame; the markers are < 3 % of it) scaled to
  grey, each gain clipped to ``[1 / wb_max_gain, wb_max_gain]``, and not applied while all
  gains are within ``1 +- wb_deadband`` (the thresholded marker edge, hence the centroid, moves
  a little with the gains; a near-grey floor keeps the calibrated balance). It follows exposure and white
  balance drift of an auto camera (x0.35 .. x1.6 exposure, +-20 % per channel, tested); a
  floor whose colour is beyond the clip stays coloured, which is what the next point is for.
* **Per-colour components**: a component of the union mask that is too large or holds more
  than one marker colour is split into one component set per colour inside its box, so two
  touching markers of different colours are two blobs, not one "ambiguous" blob.

Partly hidden markers (``blobs.partial_factor``): instead of giving up, the centroid is taken
from a circle of the known marker radius fitted to the visible arc of the blob's contour
(``arc_fit``); only if less than ``blobs.arc_min_span_deg`` of the rim is visible is the blob
rejected as ``partial``.
"""

from __future__ import annotations

from dataclasses import dataclass
from statistics import median
from typing import List, Optional, Sequence, Tuple

import cv2
import numpy as np

from .params import VisionConfig


def _components(mask: np.ndarray):
    """8-connected components with stats (Grana's algorithm: ~3x faster here than the default)."""
    return cv2.connectedComponentsWithStatsWithAlgorithm(mask, 8, cv2.CV_32S, cv2.CCL_GRANA)


@dataclass
class Blob:
    colour: int  # index into VisionConfig.palette
    x: float  # full-resolution pixel coordinates (sub-pixel centroid)
    y: float
    area: float  # full-resolution pixels
    reason: str = ""  # "" = accepted, else why it was rejected
    coarse: bool = False  # full-resolution refinement failed (centroid from the small image)
    arc: bool = False  # partly hidden: centre from a circle fitted to the visible rim


class Segmenter:
    """Colour masks and blobs for one VisionConfig (tables built once)."""

    def __init__(self, cfg: VisionConfig):
        self.cfg = cfg
        self.palette = cfg.palette
        self.lo = []
        self.hi = []
        for c in self.palette:
            h0, h1 = cfg.hsv_ranges[c]
            self.lo.append(np.array([h0, cfg.s_min, cfg.v_min], np.uint8))
            self.hi.append(np.array([h1, 255, 255], np.uint8))
        self.lut = np.zeros(256, np.uint8)
        for i, c in enumerate(self.palette):
            h0, h1 = cfg.hsv_ranges[c]
            self.lut[h0 : h1 + 1] = i + 1
        self.sv_lo = np.array([0, cfg.s_min, cfg.v_min], np.uint8)
        self.sv_hi = np.array([255, 255, 255], np.uint8)
        k = int(cfg.blobs["morph_kernel"])
        self.kernel = cv2.getStructuringElement(cv2.MORPH_RECT, (k, k)) if k > 1 else None
        self.cal_gains = np.asarray(cfg.calibration.white_balance, float)
        self.gains = self.cal_gains.copy()
        self._wb_lut: Optional[np.ndarray] = None
        self._set_lut()

    # ------------------------------------------------------------------ white balance
    def _set_lut(self) -> None:
        if np.allclose(self.gains, 1.0, atol=2e-3):
            self._wb_lut = None
            return
        ramp = np.arange(256, dtype=np.float64)[:, None] * self.gains[None, :]
        self._wb_lut = np.clip(np.rint(ramp), 0, 255).astype(np.uint8).reshape(1, 256, 3)

    def update_white_balance(self, rgb: np.ndarray) -> np.ndarray:
        """Gains for this frame: calibrated x grey-world (see the module docstring). Returns them."""
        g = self.cal_gains.copy()
        if self.cfg.hsv_auto_wb:
            h, w = rgb.shape[:2]
            step = max(1, int(np.sqrt(h * w / 2500.0)))  # ~2500 samples
            sample = rgb[step // 2 :: step, step // 2 :: step].reshape(-1, 3)
            med = np.median(sample, axis=0) * g
            lo = 12.0
            if np.all(med > lo) and np.all(med < 250.0):
                auto = np.mean(med) / med
                mx = float(self.cfg.hsv_wb_max_gain)
                if np.any(np.abs(auto - 1.0) > self.cfg.hsv_wb_deadband):
                    g = g * np.clip(auto, 1.0 / mx, mx)
        if not np.allclose(g, self.gains, atol=2e-3):
            self.gains = g
            self._set_lut()
        return self.gains

    def balance(self, rgb: np.ndarray) -> np.ndarray:
        """The image with this frame's white balance applied (the input itself if neutral)."""
        if self._wb_lut is None:
            return rgb
        return cv2.LUT(rgb, self._wb_lut)

    # ------------------------------------------------------------------ sizes
    def expected_diameter(self, width: int) -> float:
        return float(self.cfg.blobs["expected_diameter_frac"]) * width

    def factor(self, width: int) -> int:
        """Integer downscale factor for detection."""
        d = self.expected_diameter(width)
        return max(1, int(d // float(self.cfg.blobs["detect_min_diameter_px"])))

    # ------------------------------------------------------------------ masks
    def masks(self, rgb: np.ndarray) -> List[np.ndarray]:
        """One binary mask per palette colour, after white balance (used by tools and tests)."""
        self.update_white_balance(rgb)
        hsv = cv2.cvtColor(self.balance(rgb), cv2.COLOR_RGB2HSV)
        return [cv2.inRange(hsv, lo, hi) for lo, hi in zip(self.lo, self.hi)]

    def label_colours(self, rgb: np.ndarray) -> np.ndarray:
        """Per pixel: 0 = no marker colour, c + 1 = palette colour c (one HSV conversion,
        one hue look-up table, one saturation/value test)."""
        hsv = cv2.cvtColor(self.balance(rgb), cv2.COLOR_RGB2HSV)
        ids = cv2.LUT(cv2.extractChannel(hsv, 0), self.lut)
        valid = cv2.inRange(hsv, self.sv_lo, self.sv_hi)
        return cv2.bitwise_and(ids, valid)

    def _clean(self, mask: np.ndarray) -> np.ndarray:
        if self.kernel is None:
            return mask
        mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, self.kernel)
        return cv2.morphologyEx(mask, cv2.MORPH_CLOSE, self.kernel)

    # ------------------------------------------------------------------ full frame
    def detect(self, rgb: np.ndarray, ref_area: Optional[float] = None) -> List[Blob]:
        """All candidate blobs in the frame (rejected ones carry a reason).

        One connected-components pass over the union of the colour masks; each component's
        colour is its majority colour. A component that is too large or has many pixels of
        another marker colour (two touching markers, a cyan object split between the green
        and blue windows) is split into per-colour components inside its box, each judged
        on its own; what still mixes colours is rejected as ambiguous.
        Call ``update_white_balance`` first (the pipeline does, once per frame).
        """
        h, w = rgb.shape[:2]
        f = self.factor(w)
        small = rgb if f == 1 else cv2.resize(rgb, (w // f, h // f), interpolation=cv2.INTER_AREA)
        sx, sy = w / small.shape[1], h / small.shape[0]
        ids = self.label_colours(small)
        union = self._clean(cv2.compare(ids, 0, cv2.CMP_GT))
        d_small = self.expected_diameter(w) / sx
        exp_area = np.pi * d_small**2 / 4.0
        b = self.cfg.blobs
        a_min, a_max = b["area_min_factor"] * exp_area, b["area_max_factor"] * exp_area
        if ref_area is not None:  # a learnt marker area widens the window around it
            a_min = min(a_min, 0.3 * ref_area / (sx * sy))
            a_max = max(a_max, 3.0 * ref_area / (sx * sy))
        n, labels, stats, cents = _components(union)
        out: List[Blob] = []
        ncol = len(self.palette) + 1
        a_lo = max(a_min, 2.0)

        def judge(area, bw, bh):
            if area > a_max:
                return "too_large"
            if area < b["fill_min"] * bw * bh or max(bw, bh) > b["aspect_max"] * min(bw, bh):
                return "not_disc"
            return ""

        def add(ci, cx, cy, area, reason):
            out.append(Blob(ci, (cx + 0.5) * sx - 0.5, (cy + 0.5) * sy - 0.5, area * sx * sy, reason))

        for j in np.flatnonzero(stats[1:, cv2.CC_STAT_AREA] >= a_lo) + 1:
            x0, y0, bw, bh, area = (int(v) for v in stats[j])
            lab = labels[y0 : y0 + bh, x0 : x0 + bw] == j
            box = ids[y0 : y0 + bh, x0 : x0 + bw]
            counts = np.bincount(box[lab], minlength=ncol)[1:]
            ci = int(np.argmax(counts))
            reason = judge(area, bw, bh)
            mixed = counts.sum() - counts[ci] > b["ambiguous_frac"] * area
            if reason == "too_large" or mixed:
                # split by colour inside the box (touching markers, a marker on a coloured patch)
                for c in np.flatnonzero(counts >= a_lo):
                    m = self._clean(((box == c + 1) & lab).astype(np.uint8) * 255)
                    n2, _, st2, ce2 = _components(m)
                    for k in np.flatnonzero(st2[1:, cv2.CC_STAT_AREA] >= a_lo) + 1:
                        kx, ky, kw, kh, ka = (int(v) for v in st2[k])
                        add(int(c), ce2[k, 0] + x0, ce2[k, 1] + y0, ka, judge(ka, kw, kh))
                if reason == "too_large" or np.count_nonzero(counts >= a_lo) > 1:
                    continue
                reason = "ambiguous"
            cx, cy = cents[j]
            add(ci, cx, cy, area, reason)
        if f > 1:
            half = max(3, int(round(0.9 * self.expected_diameter(w))))
            for bl in out:
                if bl.reason:
                    continue
                r = self.refine(rgb, bl.colour, bl.x, bl.y, half)
                if r is None:
                    bl.coarse = True  # e.g. a merged blob larger than the window: judged by area next
                else:
                    bl.x, bl.y, bl.area = r
        return out

    # ------------------------------------------------------------------ windows
    def refine(
        self,
        rgb: np.ndarray,
        colour: int,
        x: float,
        y: float,
        half: int,
        area_range: Optional[Tuple[float, float]] = None,
    ) -> Optional[Tuple[float, float, float]]:
        """Centroid (x, y, area) of the blob of ``colour`` nearest (x, y) in a window.

        Full resolution; the window is clipped to the image. Returns None if no blob.
        """
        h, w = rgb.shape[:2]
        xi, yi = int(round(x)), int(round(y))
        x0, x1 = max(xi - half, 0), min(xi + half + 1, w)
        y0, y1 = max(yi - half, 0), min(yi + half + 1, h)
        if x1 - x0 < 3 or y1 - y0 < 3:
            return None
        roi = np.ascontiguousarray(rgb[y0:y1, x0:x1])
        hsv = cv2.cvtColor(self.balance(roi), cv2.COLOR_RGB2HSV)
        m = cv2.inRange(hsv, self.lo[colour], self.hi[colour])
        n, labels, stats, cents = _components(m)
        if n <= 1:
            return None
        areas = stats[1:, cv2.CC_STAT_AREA].astype(float)
        c = cents[1:] + (x0, y0)
        ok = areas >= 3
        if area_range is not None:
            ok &= (areas >= area_range[0]) & (areas <= area_range[1])
        if not np.any(ok):
            return None
        d2 = np.where(ok, (c[:, 0] - x) ** 2 + (c[:, 1] - y) ** 2, np.inf)
        j = int(np.argmin(d2))
        # a component touching the window edge is cut: its centroid is biased
        sx0, sy0, sw, sh = stats[j + 1, :4]
        if (
            (sx0 == 0 and x0 > 0)
            or (sy0 == 0 and y0 > 0)
            or (sx0 + sw == x1 - x0 and x1 < w)
            or (sy0 + sh == y1 - y0 and y1 < h)
        ):
            return None
        soft = soft_centroid(hsv, labels == j + 1)
        cx, cy = (float(c[j, 0]), float(c[j, 1])) if soft is None else (soft[0] + x0, soft[1] + y0)
        return cx, cy, float(areas[j])

    def rim(
        self, rgb: np.ndarray, colour: int, x: float, y: float, radius: float, min_span_deg: float
    ) -> Optional[Tuple[float, float]]:
        """Rim-fitted centre of the ``colour`` blob nearest (x, y) (full resolution)."""
        h, w = rgb.shape[:2]
        half = int(np.ceil(2.2 * radius)) + 2
        xi, yi = int(round(x)), int(round(y))
        x0, x1 = max(xi - half, 0), min(xi + half + 1, w)
        y0, y1 = max(yi - half, 0), min(yi + half + 1, h)
        if x1 - x0 < 5 or y1 - y0 < 5:
            return None
        hsv = cv2.cvtColor(self.balance(np.ascontiguousarray(rgb[y0:y1, x0:x1])), cv2.COLOR_RGB2HSV)
        m = cv2.inRange(hsv, self.lo[colour], self.hi[colour])
        n, labels, stats, cents = _components(m)
        if n <= 1:
            return None
        j = 1 + int(np.argmin(np.hypot(cents[1:, 0] + x0 - x, cents[1:, 1] + y0 - y)))
        comp = (labels == j).astype(np.uint8)
        cs, _ = cv2.findContours(comp, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
        if not cs:
            return None
        contour = max(cs, key=len).reshape(-1, 2).astype(float)
        # contour points on the window's border are where the image ends, not the disc
        inner = (
            (contour[:, 0] > 0)
            & (contour[:, 0] < x1 - x0 - 1)
            & (contour[:, 1] > 0)
            & (contour[:, 1] < y1 - y0 - 1)
        )
        vy, vx = np.nonzero(comp)
        r = rim_centre(contour[inner], np.stack([vx, vy], axis=1), radius, min_span_deg)
        return None if r is None else (r[0] + x0, r[1] + y0)


def soft_centroid(hsv: np.ndarray, comp: np.ndarray) -> Optional[Tuple[float, float]]:
    """Sub-pixel centre of a marker from its anti-aliased edge (window coordinates).

    A binary mask cuts the blurred edge at the HSV thresholds' level, which depends on the
    brightness of what lies beside it (floor texture, a light link, an occluder), so its
    centroid moves by ~0.1 px. Chroma ``max(R,G,B) - min(R,G,B)`` (= S V / 255 of the HSV
    image) of a mix of the marker colour with a grey is linear in the mix (the grey adds the
    same to every channel), so ``w = (chroma - c_bg) / (c_marker - c_bg)`` clipped to [0, 1] is
    the fraction of each pixel the disc covers; the centre is the w-weighted mean over the
    component grown by 2 px. c_marker: mean chroma of the component's interior; c_bg: median
    chroma of the ring around it. None if either cannot be had (tiny blobs: the plain
    centroid)."""
    mask = comp.astype(np.uint8)
    grown = cv2.dilate(mask, _DISC5)
    ring = cv2.dilate(grown, _DISC5) > grown
    inner = cv2.erode(mask, _DISC3) > 0
    chroma = cv2.multiply(hsv[..., 1], hsv[..., 2], dtype=cv2.CV_32F, scale=1.0 / 255.0)
    ci, cr = chroma[inner], chroma[ring]
    if ci.size < 4 or cr.size < 8:
        return None
    c_m = float(ci.mean())
    c_bg = float(np.partition(cr, cr.size // 2)[cr.size // 2])
    if c_m - c_bg < 20.0:
        return None
    w = cv2.multiply(np.clip((chroma - c_bg) * (1.0 / (c_m - c_bg)), 0.0, 1.0), grown, dtype=cv2.CV_32F)
    mo = cv2.moments(w)
    if mo["m00"] <= 0:
        return None
    return mo["m10"] / mo["m00"], mo["m01"] / mo["m00"]


_DISC3 = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (3, 3))
_DISC5 = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (5, 5))


def reject_by_area(blobs: Sequence[Blob], ref_area: Optional[float], cfg: VisionConfig) -> Optional[float]:
    """Mark merged (too big) and partly hidden (too small) blobs against a marker area.

    The reference is the learnt marker area if given, else the median area of the accepted
    blobs. Small markers get a looser lower bound: the area of a disc a few pixels across
    varies by ~0.5/r from pixel quantisation alone. Returns the reference used.
    """
    ok = [b for b in blobs if not b.reason]
    if not ok:
        return ref_area
    ref = ref_area if ref_area is not None else float(median([b.area for b in ok]))
    r_px = np.sqrt(ref / np.pi)
    lo = cfg.blobs["partial_factor"] - min(0.5 / max(r_px, 1.0), 0.4)
    hi = cfg.blobs["merged_factor"]
    for b in ok:
        if b.area > hi * ref:
            b.reason = "merged"
        elif b.area < lo * ref:
            b.reason = "partial"
        elif b.coarse:
            b.reason = "refine_failed"
    return ref


# ---------------------------------------------------------------------- partly hidden markers
_RIM_OFFSET = 0.5  # px: contour pixel centres lie about half a pixel inside the mask's edge


def rim_centre(
    contour: np.ndarray, inside: np.ndarray, radius: float, min_span_deg: float
) -> Optional[Tuple[float, float]]:
    """Centre of a disc of known ``radius`` of which only part is visible.

    ``contour``: (n, 2) boundary pixel centres of the visible part; ``inside``: (m, 2) its
    pixels. The visible rim is the part of the contour at ``radius`` from the centre; the
    edge along the occluder lies inside the circle. Candidates: the two centres at
    ``radius`` from each pair of sampled contour points; score = contour points on the
    circle (within 0.8 px), refused if visible pixels lie outside it; the best is refined by
    Gauss-Newton on its rim points. None if less than ``min_span_deg`` of rim is visible
    (a short arc does not fix the centre) or nothing fits.
    """
    pts = np.asarray(contour, float).reshape(-1, 2)
    if len(pts) < 8:
        return None
    # a whole disc (only smaller, e.g. a dim or blurred colour) is round about its centroid:
    # its plain centroid is the better estimate
    ins = np.asarray(inside, float).reshape(-1, 2)
    dc = np.hypot(*(pts - ins.mean(axis=0)).T)
    if dc.std() < 0.03 * radius + 0.25:
        return None
    rb = radius - _RIM_OFFSET
    sub = pts[np.linspace(0, len(pts) - 1, min(len(pts), 20)).astype(int)]
    i, j = np.triu_indices(len(sub), 1)
    a, b = sub[i], sub[j]
    d = np.hypot(*(b - a).T)
    ok = (d > 0.4 * rb) & (d < 2.0 * rb)
    if not np.any(ok):
        return None
    a, b, d = a[ok], b[ok], d[ok]
    mid = 0.5 * (a + b)
    h = np.sqrt(np.maximum(rb * rb - 0.25 * d * d, 0.0))
    n = np.stack([-(b - a)[:, 1], (b - a)[:, 0]], axis=1) / d[:, None]
    cands = np.vstack([mid + h[:, None] * n, mid - h[:, None] * n])  # (K, 2)
    dist = np.hypot(pts[None, :, 0] - cands[:, None, 0], pts[None, :, 1] - cands[:, None, 1])
    score = (np.abs(dist - rb) < 0.8).sum(axis=1).astype(float)
    far = np.hypot(ins[None, :, 0] - cands[:, None, 0], ins[None, :, 1] - cands[:, None, 1]).max(axis=1)
    score[far > radius + 1.0] = -1.0
    k = int(np.argmax(score))
    if score[k] < 8:
        return None
    c = cands[k].copy()
    for _ in range(6):  # Gauss-Newton, fixed radius
        v = pts - c
        r = np.hypot(*v.T)
        on = np.abs(r - rb) < 0.8
        if on.sum() < 8:
            return None
        J = -v[on] / r[on, None]
        step, *_ = np.linalg.lstsq(J, -(r[on] - rb), rcond=None)
        c += step
        if np.hypot(*step) < 1e-3:
            break
    v = pts - c
    r = np.hypot(*v.T)
    on = np.abs(r - rb) < 0.8
    ang = np.sort(np.arctan2(v[on, 1], v[on, 0]))
    if ang.size < 8:
        return None
    gaps = np.diff(np.concatenate([ang, [ang[0] + 2 * np.pi]]))
    span = 2 * np.pi - gaps.max()
    if np.degrees(span) < min_span_deg:
        return None
    # the rim must be continuous: about one contour pixel per pixel of arc, no wide holes
    if ang.size < 0.75 * span * rb or np.sort(gaps)[-2] > 0.35 * span:
        return None
    return float(c[0]), float(c[1])


def fit_partial(seg: Segmenter, rgb: np.ndarray, blobs: Sequence[Blob], ref_area: Optional[float]) -> None:
    """Give partly hidden blobs (accepted ones below ``arc_max_area`` x the marker area, and
    those rejected as ``partial``) a rim-fitted centre where possible."""
    b = seg.cfg.blobs
    if not ref_area:
        return
    radius = float(np.sqrt(ref_area / np.pi))
    if radius < b["arc_min_radius_px"]:
        return
    for bl in blobs:
        if bl.reason not in ("", "partial") or not (
            b["arc_min_area"] * ref_area <= bl.area < b["arc_max_area"] * ref_area
        ):
            continue
        r = seg.rim(rgb, bl.colour, bl.x, bl.y, radius, b["arc_min_span_deg"])
        if r is not None and np.hypot(r[0] - bl.x, r[1] - bl.y) <= radius:
            bl.x, bl.y = r
            bl.reason = ""
            bl.arc = True
