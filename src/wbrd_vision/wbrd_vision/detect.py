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
    colour: int          # index into VisionConfig.palette
    x: float             # full-resolution pixel coordinates (sub-pixel centroid)
    y: float
    area: float          # full-resolution pixels
    reason: str = ""     # "" = accepted, else why it was rejected
    coarse: bool = False  # full-resolution refinement failed (centroid from the small image)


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
            self.lut[h0:h1 + 1] = i + 1
        self.sv_lo = np.array([0, cfg.s_min, cfg.v_min], np.uint8)
        self.sv_hi = np.array([255, 255, 255], np.uint8)
        k = int(cfg.blobs["morph_kernel"])
        self.kernel = cv2.getStructuringElement(cv2.MORPH_RECT, (k, k)) if k > 1 else None

    # ------------------------------------------------------------------ sizes
    def expected_diameter(self, width: int) -> float:
        return float(self.cfg.blobs["expected_diameter_frac"]) * width

    def factor(self, width: int) -> int:
        """Integer downscale factor for detection."""
        d = self.expected_diameter(width)
        return max(1, int(d // float(self.cfg.blobs["detect_min_diameter_px"])))

    # ------------------------------------------------------------------ masks
    def masks(self, rgb: np.ndarray) -> List[np.ndarray]:
        """One binary mask per palette colour (used by tools and tests)."""
        hsv = cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV)
        return [cv2.inRange(hsv, lo, hi) for lo, hi in zip(self.lo, self.hi)]

    def label_colours(self, rgb: np.ndarray) -> np.ndarray:
        """Per pixel: 0 = no marker colour, c + 1 = palette colour c (one HSV conversion,
        one hue look-up table, one saturation/value test)."""
        hsv = cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV)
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
        colour is its majority colour, and a component with many pixels of another marker
        colour is rejected as ambiguous (e.g. two touching markers, or a cyan object split
        between the green and blue windows).
        """
        h, w = rgb.shape[:2]
        f = self.factor(w)
        small = rgb if f == 1 else cv2.resize(rgb, (w // f, h // f), interpolation=cv2.INTER_AREA)
        sx, sy = w / small.shape[1], h / small.shape[0]
        ids = self.label_colours(small)
        union = self._clean(cv2.compare(ids, 0, cv2.CMP_GT))
        d_small = self.expected_diameter(w) / sx
        exp_area = np.pi * d_small ** 2 / 4.0
        b = self.cfg.blobs
        a_min, a_max = b["area_min_factor"] * exp_area, b["area_max_factor"] * exp_area
        if ref_area is not None:  # a learnt marker area widens the window around it
            a_min = min(a_min, 0.3 * ref_area / (sx * sy))
            a_max = max(a_max, 3.0 * ref_area / (sx * sy))
        n, labels, stats, cents = _components(union)
        out: List[Blob] = []
        ncol = len(self.palette) + 1
        for j in np.flatnonzero(stats[1:, cv2.CC_STAT_AREA] >= max(a_min, 2.0)) + 1:
            x0, y0, bw, bh, area = (int(v) for v in stats[j])
            sub = ids[y0:y0 + bh, x0:x0 + bw][labels[y0:y0 + bh, x0:x0 + bw] == j]
            counts = np.bincount(sub, minlength=ncol)[1:]
            ci = int(np.argmax(counts))
            reason = ""
            if area > a_max:
                reason = "too_large"
            elif area < b["fill_min"] * bw * bh or max(bw, bh) > b["aspect_max"] * min(bw, bh):
                reason = "not_disc"
            elif counts.sum() - counts[ci] > b["ambiguous_frac"] * area:
                reason = "ambiguous"
            cx, cy = cents[j]
            out.append(Blob(ci, (cx + 0.5) * sx - 0.5, (cy + 0.5) * sy - 0.5, area * sx * sy, reason))
        if f > 1:
            half = max(3, int(round(0.9 * self.expected_diameter(w))))
            for bl in out:
                if bl.reason:
                    continue
                r = self.refine(rgb, bl.colour, bl.x, bl.y, half)
                if r is None:
                    bl.coarse = True   # e.g. a merged blob larger than the window: judged by area next
                else:
                    bl.x, bl.y, bl.area = r
        return out

    # ------------------------------------------------------------------ windows
    def refine(self, rgb: np.ndarray, colour: int, x: float, y: float, half: int,
               area_range: Optional[Tuple[float, float]] = None) -> Optional[Tuple[float, float, float]]:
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
        hsv = cv2.cvtColor(roi, cv2.COLOR_RGB2HSV)
        m = cv2.inRange(hsv, self.lo[colour], self.hi[colour])
        n, _, stats, cents = _components(m)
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
        if (sx0 == 0 and x0 > 0) or (sy0 == 0 and y0 > 0) or \
                (sx0 + sw == x1 - x0 and x1 < w) or (sy0 + sh == y1 - y0 and y1 < h):
            return None
        return float(c[j, 0]), float(c[j, 1]), float(areas[j])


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
