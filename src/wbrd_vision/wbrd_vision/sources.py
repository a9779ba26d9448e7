"""Frame sources without ROS: V4L2 camera, video file, image folder (RGB uint8 frames).

``read()`` returns (rgb, capture_time_s) or None at the end / on a dropped frame. The capture
time is ``time.time()`` right after the grab (the caller maps it onto its clock); V4L2 is
opened with a frame queue of 1 so the frame is the newest, not one waiting in a buffer.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Dict, Optional, Tuple

import cv2
import numpy as np

IMAGE_EXT = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".ppm")


class SourceError(RuntimeError):
    pass


class FolderSource:
    def __init__(self, path: str, loop: bool = False):
        self.files = (
            sorted(p for p in Path(path).iterdir() if p.suffix.lower() in IMAGE_EXT)
            if Path(path).is_dir()
            else []
        )
        if not self.files:
            raise SourceError(f"no images ({', '.join(IMAGE_EXT)}) in folder {path!r}")
        self.loop = loop
        self.i = 0

    def frame_size(self) -> Tuple[int, int]:
        """(width, height) of the first image."""
        im = cv2.imread(str(self.files[0]), cv2.IMREAD_COLOR)
        if im is None:
            raise SourceError(f"cannot read image {self.files[0]}")
        return im.shape[1], im.shape[0]

    def read(self) -> Optional[Tuple[np.ndarray, float]]:
        if self.i >= len(self.files):
            if not self.loop:
                return None
            self.i = 0
        f = self.files[self.i]
        self.i += 1
        bgr = cv2.imread(str(f), cv2.IMREAD_COLOR)
        if bgr is None:
            raise SourceError(f"cannot read image {f}")
        return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB), time.time()

    def close(self):
        pass


class VideoSource:
    """A recorded video, played at its own stamps: a frame's capture time is the first frame's
    wall time plus the frame's position in the file (CAP_PROP_POS_MSEC), so the stamps keep
    the recording's spacing whatever the pace of ``read``; ``fps`` is the file's (0: unknown)."""

    def __init__(self, path: str, loop: bool = False):
        if not Path(path).is_file():
            raise SourceError(f"video file not found: {path!r}")
        self.path = path
        self.cap = cv2.VideoCapture(path)
        if not self.cap.isOpened():
            raise SourceError(f"cannot open video {path!r}")
        self.loop = loop
        self.fps = float(self.cap.get(cv2.CAP_PROP_FPS) or 0.0)
        self._t0: Optional[float] = None  # wall time of the first frame
        self._lap = 0.0  # s of the file played in earlier loops

    def frame_size(self) -> Tuple[int, int]:
        return int(self.cap.get(cv2.CAP_PROP_FRAME_WIDTH)), int(self.cap.get(cv2.CAP_PROP_FRAME_HEIGHT))

    def _position(self) -> float:
        """The frame just read's time in the file, s (from its index when the container has
        no timestamps)."""
        ms = float(self.cap.get(cv2.CAP_PROP_POS_MSEC))
        if ms > 0.0 or self.fps <= 0.0:
            return ms * 1e-3
        return (float(self.cap.get(cv2.CAP_PROP_POS_FRAMES)) - 1.0) / self.fps

    def read(self) -> Optional[Tuple[np.ndarray, float]]:
        ok, bgr = self.cap.read()
        if not ok and self.loop:
            self._lap += self._position() + (1.0 / self.fps if self.fps > 0 else 0.0)
            self.cap.set(cv2.CAP_PROP_POS_FRAMES, 0)
            ok, bgr = self.cap.read()
        if not ok:
            return None
        t = self._lap + self._position()
        if self._t0 is None:
            self._t0 = time.time() - t
        return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB), self._t0 + t

    def close(self):
        self.cap.release()


def v4l2_name(device: str) -> str:
    """The V4L2 card name of ``device`` (/sys/class/video4linux/videoN/name), '' if unknown."""
    dev = Path(f"/dev/video{device}" if str(device).isdigit() else str(device))
    try:
        return (Path("/sys/class/video4linux") / dev.resolve().name / "name").read_text().strip()
    except OSError:
        return ""


# what V4L2Source sets, in order: (name, OpenCV property); values asked -> read back
V4L2_CONTROLS = (
    ("buffer_size", cv2.CAP_PROP_BUFFERSIZE),
    ("width", cv2.CAP_PROP_FRAME_WIDTH),
    ("height", cv2.CAP_PROP_FRAME_HEIGHT),
    ("fps", cv2.CAP_PROP_FPS),
    ("auto_exposure", cv2.CAP_PROP_AUTO_EXPOSURE),
    ("exposure", cv2.CAP_PROP_EXPOSURE),
    ("gain", cv2.CAP_PROP_GAIN),
    ("auto_white_balance", cv2.CAP_PROP_AUTO_WB),
    ("white_balance", cv2.CAP_PROP_WB_TEMPERATURE),
)


def set_controls(cap, asked: Dict[str, Optional[float]]) -> Dict[str, Tuple[float, float, bool]]:
    """Set each control of ``asked`` (names of V4L2_CONTROLS; None = leave) and read it back:
    name -> (asked, read back, accepted). A control counts as accepted when ``cap.set``
    succeeded and the value read back is the one asked (within 1 %, fps 0.5 Hz)."""
    out: Dict[str, Tuple[float, float, bool]] = {}
    for name, prop in V4L2_CONTROLS:
        want = asked.get(name)
        if want is None:
            continue
        ok = bool(cap.set(prop, float(want)))
        got = float(cap.get(prop))
        tol = 0.5 if name == "fps" else max(0.01 * abs(float(want)), 1e-6)
        out[name] = (float(want), got, ok and abs(got - float(want)) <= tol)
    return out


def controls_text(report: Dict[str, Tuple[float, float, bool]]) -> str:
    """'width 640 ok, exposure 100 -> 156 REFUSED, ...' (what the camera accepted)."""
    return ", ".join(
        f"{k} {a:g} ok" if acc else f"{k} {a:g} -> {g:g} REFUSED" for k, (a, g, acc) in report.items()
    )


class V4L2Source:
    """A V4L2 camera with fixed exposure, gain and white balance and a frame queue of 1.

    Every control set is read back (``self.controls``: name -> (asked, read back, accepted);
    ``controls_text``), so what the camera accepted is reported, not assumed."""

    def __init__(
        self,
        device: str = "/dev/video0",
        width: int = 640,
        height: int = 480,
        fps: float = 20.0,
        exposure: float = 100.0,
        white_balance: float = 4600.0,
        gain: Optional[float] = None,
    ):
        dev = int(device) if str(device).isdigit() else device
        self.cap = cv2.VideoCapture(dev, cv2.CAP_V4L2)
        if not self.cap.isOpened():
            raise SourceError(f"cannot open V4L2 device {device!r}")
        self.name = v4l2_name(str(device))
        self.controls = set_controls(
            self.cap,
            {
                "buffer_size": 1,
                "width": width,
                "height": height,
                "fps": fps,
                "auto_exposure": 1,  # V4L2: 1 = manual
                "exposure": exposure,
                "gain": gain,
                "auto_white_balance": 0,
                "white_balance": white_balance,
            },
        )

    def frame_size(self) -> Tuple[int, int]:
        """What the camera gives (read back), not what was asked."""
        return int(self.cap.get(cv2.CAP_PROP_FRAME_WIDTH)), int(self.cap.get(cv2.CAP_PROP_FRAME_HEIGHT))

    def read(self) -> Optional[Tuple[np.ndarray, float]]:
        if not self.cap.grab():
            return None
        t = time.time()
        ok, bgr = self.cap.retrieve()
        if not ok:
            return None
        return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB), t

    def close(self):
        self.cap.release()


def open_source(kind: str, path: str = "", device: str = "/dev/video0", loop: bool = False, **v4l2):
    if kind == "folder":
        return FolderSource(path, loop)
    if kind == "video":
        return VideoSource(path, loop)
    if kind == "v4l2":
        return V4L2Source(device, **v4l2)
    raise SourceError(f"unknown source {kind!r} (v4l2 | video | folder | topic)")


def open_path(path: str, loop: bool = False):
    """A folder, a video or a single image, by what the path is."""
    p = Path(path)
    if p.is_dir():
        return FolderSource(path, loop)
    if p.suffix.lower() in IMAGE_EXT:
        src = FolderSource.__new__(FolderSource)
        src.files, src.loop, src.i = [p], False, 0
        if not p.is_file():
            raise SourceError(f"image not found: {path!r}")
        return src
    if str(path).startswith("/dev/video") or str(path).isdigit():
        return V4L2Source(path)
    return VideoSource(path, loop)
