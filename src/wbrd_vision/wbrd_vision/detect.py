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
  resolution in a small window (the same routine the tracker uses). At these sizes
  OpenCV's and numpy's cost per call outweighs the cost per pixel, so the windows of all
  markers are processed side by side in one strip (``Segmenter.refine_many``,
  ``soft_centroids``): same results as one window at a time, a fraction of the calls.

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
from functools import lru_cache
from statistics import median
from typing import List, Optional, Sequence, Tuple

import cv2
import numpy as np

from .params import VisionConfig


def _components(mask: np.ndarray):
    """8-connected components with stats (Grana's algorithm: ~3x faster here than the default;
    16-bit labels, ~2x faster again, wherever the most labels an image can have fit in them)."""
    h, w = mask.shape[:2]
    ltype = cv2.CV_16U if ((h + 1) // 2) * ((w + 1) // 2) < 65535 else cv2.CV_32S
    return cv2.connectedComponentsWithStatsWithAlgorithm(mask, 8, ltype, cv2.CCL_GRANA)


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
        k = int(cfg.blobs.morph_kernel)
        self.kernel = cv2.getStructuringElement(cv2.MORPH_RECT, (k, k)) if k > 1 else None
        self.kernel2 = cv2.getStructuringElement(cv2.MORPH_RECT, (2 * k - 1, 2 * k - 1)) if k > 1 else None
        self.cal_gains = np.asarray(cfg.calibration.white_balance, float)
        self.gains = self.cal_gains.copy()
        self._wb_lut: Optional[np.ndarray] = None
        self._set_lut()
        # why this frame's lighting is outside what the white balance corrects ("" = inside)
        self.lighting = ""
        self._small: Optional[Tuple[np.ndarray, np.ndarray]] = None  # (frame, detection image)
        self._bounds: dict = {}  # strip inRange bounds by (window side, pitch, colours)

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
        self.lighting = ""
        if self.cfg.hsv_auto_wb:
            h, w = rgb.shape[:2]
            step = max(1, int(np.sqrt(h * w / 2500.0)))  # ~2500 samples
            med = channel_medians(rgb[step // 2 :: step, step // 2 :: step]) * g
            lo = 12.0
            if np.all(med > lo) and np.all(med < 250.0):
                auto = np.mean(med) / med
                mx = float(self.cfg.hsv_wb_max_gain)
                if np.any(np.abs(auto - 1.0) > self.cfg.hsv_wb_deadband):
                    g = g * np.clip(auto, 1.0 / mx, mx)
                if np.any(auto > mx) or np.any(auto < 1.0 / mx):
                    self.lighting = (
                        f"white balance beyond x{mx:g} (floor R,G,B {np.round(med).astype(int).tolist()})"
                    )
            else:
                # the floor too dark or clipped: the gains cannot be estimated
                self.lighting = f"floor too dark or saturated (R,G,B {np.round(med).astype(int).tolist()})"
        if np.any(np.abs(g - self.gains) > 2e-3 + 1e-5 * np.abs(self.gains)):  # np.allclose, faster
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
        return float(self.cfg.blobs.expected_diameter_frac) * width

    def factor(self, width: int) -> int:
        """Integer downscale factor for detection."""
        d = self.expected_diameter(width)
        return max(1, int(d // float(self.cfg.blobs.detect_min_diameter_px)))

    def downscale(self, rgb: np.ndarray) -> np.ndarray:
        """The detection image (``factor`` x smaller, area average), kept for ``detect`` of the
        same frame: made before ``update_white_balance`` it leaves the frame in the cache
        for the white-balance samples."""
        if self._small is not None and self._small[0] is rgb:
            return self._small[1]
        h, w = rgb.shape[:2]
        f = self.factor(w)
        small = rgb if f == 1 else cv2.resize(rgb, (w // f, h // f), interpolation=cv2.INTER_AREA)
        self._small = (rgb, small)
        return small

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
        """Opening then closing with the k x k square: erode k, dilate k, dilate k, erode k,
        done as erode k, dilate 2k-1, erode k (two dilations by a square are one by the larger
        square, also at the image border)."""
        if self.kernel is None:
            return mask
        mask = cv2.erode(mask, self.kernel)
        mask = cv2.dilate(mask, self.kernel2)
        return cv2.erode(mask, self.kernel)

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
        small = self.downscale(rgb)
        self._small = None
        sx, sy = w / small.shape[1], h / small.shape[0]
        b = self.cfg.blobs
        ids = self.label_colours(small)
        # clean-up and components only inside the box of the marker-coloured pixels plus
        # the clean-up's reach: the same components as over the whole image (opening and
        # closing never leave that box), in a fraction of the time
        bx, by, bw0, bh0 = cv2.boundingRect(ids)  # of the non-zero pixels
        pad = 2 * int(b.morph_kernel) + 1
        ox, oy = max(bx - pad, 0), max(by - pad, 0)
        ex, ey = min(bx + bw0 + pad, ids.shape[1]), min(by + bh0 + pad, ids.shape[0])
        ids = np.ascontiguousarray(ids[oy:ey, ox:ex])
        union = self._clean(cv2.compare(ids, 0, cv2.CMP_GT))
        d_small = self.expected_diameter(w) / sx
        exp_area = np.pi * d_small**2 / 4.0
        a_min, a_max = b.area_min_factor * exp_area, b.area_max_factor * exp_area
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
            if area < b.fill_min * bw * bh or max(bw, bh) > b.aspect_max * min(bw, bh):
                return "not_disc"
            return ""

        def add(ci, cx, cy, area, reason):
            out.append(
                Blob(ci, (cx + ox + 0.5) * sx - 0.5, (cy + oy + 0.5) * sy - 0.5, area * sx * sy, reason)
            )

        stl = stats.tolist()
        for j in (np.flatnonzero(stats[1:, cv2.CC_STAT_AREA] >= a_lo) + 1).tolist():
            x0, y0, bw, bh, area = stl[j]
            lab = labels[y0 : y0 + bh, x0 : x0 + bw] == j
            box = ids[y0 : y0 + bh, x0 : x0 + bw]
            counts = np.bincount(box[lab], minlength=ncol)[1:]
            cl = counts.tolist()
            ci = cl.index(max(cl))  # the first of the largest, as argmax
            reason = judge(area, bw, bh)
            mixed = sum(cl) - cl[ci] > b.ambiguous_frac * area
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
            todo = [bl for bl in out if not bl.reason]
            for bl, r in zip(
                todo, self.refine_many(rgb, [(bl.colour, bl.x, bl.y) for bl in todo], half, gap=4)
            ):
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
        return self.refine_many(rgb, [(colour, x, y)], half, area_range)[0]

    def refine_many(
        self,
        rgb: np.ndarray,
        requests: Sequence[Tuple[int, float, float]],
        half: int,
        area_range: Optional[Tuple[float, float]] = None,
        gap: int = 1,
    ) -> List[Optional[Tuple[float, float, float]]]:
        """``refine`` for several (colour, x, y) at once, one result (or None) per request.

        The windows are copied side by side into one strip, ``gap`` empty columns apart, so
        the colour conversion, the thresholds (per-window bounds) and the connected components
        run once for all of them; OpenCV's cost per call, not per pixel, dominates at this
        size. Each window's blob is the same as if it were searched alone. ``gap >= 4`` lets
        the soft centroids of blobs that fill their whole window work on the strip in place
        (no soft-centroid ring crosses 4 columns).
        """
        h, w = rgb.shape[:2]
        side = 2 * half + 1
        pitch = side + max(gap, 1)
        out: List[Optional[Tuple[float, float, float]]] = [None] * len(requests)
        wins = []
        for i, (colour, x, y) in enumerate(requests):
            xi, yi = int(round(x)), int(round(y))
            x0, x1 = max(xi - half, 0), min(xi + half + 1, w)
            y0, y1 = max(yi - half, 0), min(yi + half + 1, h)
            if x1 - x0 >= 3 and y1 - y0 >= 3:
                wins.append((i, int(colour), float(x), float(y), x0, x1, y0, y1))
        if not wins:
            return out
        k = len(wins)
        strip = np.zeros((side, pitch * k, 3), np.uint8)
        for s, (_, _, _, _, x0, x1, y0, y1) in enumerate(wins):
            strip[: y1 - y0, s * pitch : s * pitch + x1 - x0] = rgb[y0:y1, x0:x1]
        hsv = cv2.cvtColor(self.balance(strip), cv2.COLOR_RGB2HSV)
        lo, hi = self._strip_bounds(side, pitch, tuple(wv[1] for wv in wins))
        m = cv2.inRange(hsv, lo, hi)
        for s, (_, _, _, _, x0, x1, y0, y1) in enumerate(wins):
            if x1 - x0 < side or y1 - y0 < side:  # outside a window clipped by the image
                m[:, s * pitch + x1 - x0 : s * pitch + side] = 0
                m[y1 - y0 :, s * pitch : s * pitch + side] = 0
        n, labels, stats, cents = _components(m)
        if n <= 1:
            return out
        st = stats[1:]
        slot = st[:, cv2.CC_STAT_LEFT] // pitch  # no component crosses the empty columns
        areas = st[:, cv2.CC_STAT_AREA].astype(float)
        ok = areas >= 3
        if area_range is not None:
            ok &= (areas >= area_range[0]) & (areas <= area_range[1])
        win = np.array([wv[2:] for wv in wins], dtype=float)  # x, y, x0, x1, y0, y1 per window
        wi = win[slot]
        cx = cents[1:, 0] - slot * pitch + wi[:, 2]  # image coordinates
        cy = cents[1:, 1] + wi[:, 4]
        d2 = np.where(ok, (cx - wi[:, 0]) ** 2 + (cy - wi[:, 1]) ** 2, np.inf)
        order = np.lexsort((d2, slot))  # per window, nearest first (ties: lowest label, as alone)
        ss = slot[order]
        first = np.flatnonzero(np.concatenate([[True], ss[1:] != ss[:-1]]))
        stl = st.tolist()
        boxes: List[Tuple[int, int, int, int, int]] = []
        found = []
        wins_of = []
        clipped = False
        for s, j in zip(ss[first].tolist(), order[first].tolist()):
            if not np.isfinite(d2[j]):
                continue
            i, _, _, _, x0, x1, y0, y1 = wins[s]
            sx0, sy0, sw, sh = stl[j][:4]
            lx = sx0 - s * pitch
            # a component touching the window edge is cut: its centroid is biased
            if (
                (lx == 0 and x0 > 0)
                or (sy0 == 0 and y0 > 0)
                or (lx + sw == x1 - x0 and x1 < w)
                or (sy0 + sh == y1 - y0 and y1 < h)
            ):
                continue
            # soft centroid on the component's box + the 4 px its ring reaches (same result
            # as on the whole window: nothing farther takes part)
            ax0, ax1 = max(sx0 - 4, s * pitch), min(sx0 + sw + 4, s * pitch + x1 - x0)
            ay0, ay1 = max(sy0 - 4, 0), min(sy0 + sh + 4, y1 - y0)
            boxes.append((ay0, ay1, ax0, ax1, j + 1))
            wins_of.append(wins[s][2:])
            clipped = clipped or ax1 - ax0 != sw + 8 or ay1 - ay0 != sh + 8
            found.append((i, float(cx[j]), float(cy[j]), float(areas[j]), x0 - s * pitch + ax0, y0 + ay0))
        whole = gap >= 4 and all(
            b[0] == 0 and b[1] == f[5] - f[4] and b[3] - b[2] == f[3] - f[2] for b, f in zip(boxes, wins_of)
        )
        soft_all = soft_centroids(hsv, labels, boxes, clipped, (pitch, n) if whole else None)
        for (i, cx_, cy_, a, ox, oy), soft in zip(found, soft_all):
            out[i] = (cx_, cy_, a) if soft is None else (soft[0] + ox, soft[1] + oy, a)
        return out

    def _strip_bounds(self, side: int, pitch: int, colours: Tuple[int, ...]) -> Tuple[np.ndarray, np.ndarray]:
        """inRange bounds for a strip of windows of these colours, ``pitch`` apart (cached)."""
        key = (side, pitch, colours)
        b = self._bounds.get(key)
        if b is None:
            if len(self._bounds) > 64:
                self._bounds.clear()
            lo = np.stack([self.lo[c] for c in colours])[:, None, :]
            hi = np.stack([self.hi[c] for c in colours])[:, None, :]
            shape = (side, len(colours) * pitch, 3)
            lo = np.repeat(lo, pitch, axis=1)  # (windows, pitch, 3)
            hi = np.repeat(hi, pitch, axis=1)
            lo[:, side:], hi[:, side:] = 255, 0  # the empty columns between windows: never in range
            b = (
                np.ascontiguousarray(np.broadcast_to(lo.reshape(1, -1, 3), shape)),
                np.ascontiguousarray(np.broadcast_to(hi.reshape(1, -1, 3), shape)),
            )
            self._bounds[key] = b
        return b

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


def channel_medians(img: np.ndarray) -> np.ndarray:
    """Per-channel median of a uint8 image, ``np.median`` exactly (from histograms)."""
    v = np.ascontiguousarray(img).reshape(-1, 3)
    cum = np.cumsum([np.bincount(v[:, c], minlength=256) for c in range(3)], axis=1)
    n = v.shape[0]
    lo = np.count_nonzero(cum <= (n - 1) // 2, axis=1)
    hi = np.count_nonzero(cum <= n // 2, axis=1)
    return 0.5 * (lo + hi)


def soft_centroids(
    hsv: np.ndarray,
    labels: np.ndarray,
    boxes: Sequence[Tuple[int, int, int, int, int]],
    clipped: bool = True,
    laid_out: Optional[Tuple[int, int]] = None,
) -> List[Optional[Tuple[float, float]]]:
    """Sub-pixel centres of markers from their anti-aliased edge.

    A binary mask cuts the blurred edge at the HSV thresholds' level, which depends on the
    brightness of what lies beside it (floor texture, a light link, an occluder), so its
    centroid moves by ~0.1 px. Chroma ``max(R,G,B) - min(R,G,B)`` (= S V / 255 of the HSV
    image) of a mix of the marker colour with a grey is linear in the mix (the grey adds the
    same to every channel), so ``w = (chroma - c_bg) / (c_marker - c_bg)`` clipped to [0, 1] is
    the fraction of each pixel the disc covers; the centre is the w-weighted mean over the
    component grown by 2 px. c_marker: mean chroma of the component's interior; c_bg: median
    chroma of the ring 2-4 px around it. None where either cannot be had (tiny blobs: the
    plain centroid).

    ``boxes``: (y0, y1, x0, x1, label) per marker: component ``label`` of ``labels`` and the
    box of ``hsv`` it is judged in (nothing beyond the box takes part; its edge counts as
    the image's edge; ``clipped=False`` promises every component lies >= 4 px inside its box,
    which saves the masking). Returns centres in box coordinates. All boxes are copied side
    by side into one strip, 4 px apart (a ring never reaches the next box), so each
    morphological step and sum runs once for all markers instead of once per marker; with
    ``laid_out=(pitch, n_labels)`` the boxes are whole windows of ``hsv`` already laid out
    ``pitch`` (>= box width + 4) apart, as ``Segmenter.refine_many`` builds them, and are
    used in place.
    """
    k = len(boxes)
    if k == 0:
        return []
    if laid_out is not None:  # the boxes are whole windows of a strip already 'pitch' apart
        pitch, n_labels = laid_out
        bh, k = hsv.shape[0], hsv.shape[1] // pitch
        slot = [b[2] // pitch for b in boxes]
        sel = np.zeros(max(n_labels, 256), np.uint8)
        sel[[b[4] for b in boxes]] = 1
        mask = cv2.LUT(labels.astype(np.uint8), sel[:256]) if n_labels <= 256 else sel[labels]
        px = hsv
        sizes = [(0, 0)] * k
        for s, (y0, y1, x0, x1, _) in zip(slot, boxes):
            sizes[s] = (y1 - y0, x1 - x0)
    else:  # copy each box into a strip of its own
        slot = list(range(k))
        bh = max(b[1] - b[0] for b in boxes)
        pitch = max(b[3] - b[2] for b in boxes) + 4
        mask = np.zeros((bh, k * pitch), np.uint8)
        px = np.zeros((bh, k * pitch, 3), np.uint8)
        for s, (y0, y1, x0, x1, lab) in enumerate(boxes):
            o = s * pitch
            mask[: y1 - y0, o : o + x1 - x0] = labels[y0:y1, x0:x1] == lab
            px[: y1 - y0, o : o + x1 - x0] = hsv[y0:y1, x0:x1]
        sizes = [(b[1] - b[0], b[3] - b[2]) for b in boxes]
    grown = cv2.dilate(mask, _DISC5)
    ring = cv2.dilate(grown, _DISC5) > grown
    if clipped:  # a box cut by the window's edge: what lies beyond it takes no part
        valid, outside = _box_masks(bh, pitch, tuple(sizes))
        grown = cv2.bitwise_and(grown, valid)
        ring &= valid.view(bool)
        # outside a box counts as foreground, as the image border does for the erosion
        inner = cv2.bitwise_and(cv2.erode(cv2.bitwise_or(mask, outside), _DISC3), valid).view(bool)
    else:  # every component lies >= 4 px inside its box: nothing reaches beyond it
        inner = cv2.erode(mask, _DISC3).view(bool)
    chroma = cv2.multiply(px[..., 1], px[..., 2], dtype=cv2.CV_32F, scale=1.0 / 255.0)

    def per_box(a):  # sums over each box
        return a.sum(axis=0, dtype=np.float64).reshape(k, pitch).sum(axis=1)

    n_in = per_box(inner)
    c_m = per_box(chroma * inner) / np.maximum(n_in, 1.0)
    # median of each ring: one sort of (box number x 1000 + chroma), exact in float64
    base = np.repeat(np.arange(k) * 1000.0, pitch)
    keys = np.sort((chroma + base)[ring])
    n_ring = per_box(ring).astype(np.intp)
    mid = np.cumsum(n_ring) - n_ring + n_ring // 2
    c_bg = keys[np.minimum(mid, max(keys.size - 1, 0))] - np.arange(k) * 1000.0 if keys.size else np.zeros(k)
    use = (n_in >= 4) & (n_ring >= 8) & (c_m - c_bg >= 20.0)
    out: List[Optional[Tuple[float, float]]] = [None] * len(boxes)
    if not np.any(use):
        return out
    c3 = chroma.reshape(bh, k, pitch)
    inv = np.where(use, 1.0 / np.where(use, c_m - c_bg, 1.0), 0.0).astype(np.float32)
    wt = c3 - c_bg.astype(np.float32)[None, :, None]
    wt *= inv[None, :, None]
    np.maximum(wt, 0.0, out=wt)
    np.minimum(wt, 1.0, out=wt)
    wt *= grown.reshape(bh, k, pitch)
    cols = np.sum(wt, axis=0, dtype=np.float64)  # (k, pitch)
    m00 = cols.sum(axis=1)
    m10 = cols @ np.arange(pitch, dtype=np.float64)
    m01 = np.arange(bh, dtype=np.float64) @ wt.reshape(bh * k, pitch).sum(axis=1, dtype=np.float64).reshape(
        bh, k
    )
    good = (use & (m00 > 0)).tolist()
    for i, s in enumerate(slot):
        if good[s]:
            out[i] = float(m10[s] / m00[s]), float(m01[s] / m00[s])
    return out


@lru_cache(maxsize=64)
def _box_masks(bh: int, pitch: int, sizes: Tuple[Tuple[int, int], ...]) -> Tuple[np.ndarray, np.ndarray]:
    """(inside, outside) 0/1 masks of a strip of boxes of these (height, width), ``pitch`` apart."""
    valid = np.zeros((bh, len(sizes) * pitch), np.uint8)
    for s, (h, w) in enumerate(sizes):
        valid[:h, s * pitch : s * pitch + w] = 1
    return valid, 1 - valid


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
    lo = cfg.blobs.partial_factor - min(0.5 / max(r_px, 1.0), 0.4)
    hi = cfg.blobs.merged_factor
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
    if radius < b.arc_min_radius_px:
        return
    for bl in blobs:
        if bl.reason not in ("", "partial") or not (
            b.arc_min_area * ref_area <= bl.area < b.arc_max_area * ref_area
        ):
            continue
        r = seg.rim(rgb, bl.colour, bl.x, bl.y, radius, b.arc_min_span_deg)
        if r is not None and np.hypot(r[0] - bl.x, r[1] - bl.y) <= radius:
            bl.x, bl.y = r
            bl.reason = ""
            bl.arc = True
