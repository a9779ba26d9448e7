"""Frame sources without ROS: V4L2 camera, video file, image folder, a bag's image topic (RGB
uint8 frames).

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


def decode_compressed(fmt: str, data) -> np.ndarray:
    """A sensor_msgs/CompressedImage's data -> HxWx3 uint8 RGB (PNG or JPEG, BGR inside)."""
    bgr = cv2.imdecode(np.frombuffer(bytes(data), np.uint8), cv2.IMREAD_COLOR)
    if bgr is None:
        raise SourceError(f"frame not decodable (format {fmt!r})")
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


def decode_raw(msg) -> np.ndarray:
    """A decoded sensor_msgs/Image (rgb8 | bgr8) -> HxWx3 uint8 RGB."""
    if msg.encoding not in ("rgb8", "bgr8"):
        raise SourceError(f"image encoding {msg.encoding!r} (rgb8 | bgr8)")
    a = np.frombuffer(bytes(msg.data), np.uint8).reshape(msg.height, msg.step)[:, : 3 * msg.width]
    a = a.reshape(msg.height, msg.width, 3)
    return np.ascontiguousarray(a[..., ::-1] if msg.encoding == "bgr8" else a)


class BagSource:
    """A recorded bag's image topic (sensor_msgs/CompressedImage, e.g. ``/wbrd/camera/compressed``,
    or sensor_msgs/Image, e.g. ``/wbrd/camera/image_raw``), played at its own stamps like a
    video: a frame's capture time is the first frame's wall time plus its header stamp's offset
    from the first one; a frame recorded twice (same stamp) is played once. The messages are
    read at start (decoded one by one as played); ``fps`` from the median stamp spacing."""

    def __init__(self, path: str, topic: str = "/wbrd/camera/compressed", loop: bool = False):
        from mcap_ros2.reader import read_ros2_messages

        from wbrd_bag.bag_reader import mcap_files

        if not Path(path).exists():
            raise SourceError(f"bag not found: {path!r}")
        frames, seen = [], set()
        try:
            for f in mcap_files(Path(path)):
                for m in read_ros2_messages(str(f), topics=[topic]):
                    msg = m.ros_msg
                    st = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
                    if st not in seen:
                        seen.add(st)
                        frames.append((st, msg))
        except Exception as exc:  # noqa: BLE001 - any unreadable bag: a clear SourceError
            raise SourceError(f"cannot read bag {path!r}: {exc}") from exc
        if not frames:
            raise SourceError(f"no {topic} messages in bag {path!r}")
        frames.sort(key=lambda x: x[0])
        self.frames, self.loop, self.i = frames, loop, 0
        gaps = np.diff([t for t, _ in frames])
        self.fps = float(1.0 / np.median(gaps)) if len(gaps) and np.median(gaps) > 0 else 0.0
        self._t0: Optional[float] = None
        self._lap = 0.0

    def _decode(self, msg) -> np.ndarray:
        return decode_compressed(msg.format, msg.data) if hasattr(msg, "format") else decode_raw(msg)

    def frame_size(self) -> Tuple[int, int]:
        h, w = self._decode(self.frames[0][1]).shape[:2]
        return w, h

    def read(self) -> Optional[Tuple[np.ndarray, float]]:
        if self.i >= len(self.frames):
            if not self.loop:
                return None
            self._lap += self.frames[-1][0] - self.frames[0][0] + (1.0 / self.fps if self.fps else 0.0)
            self.i = 0
        t, msg = self.frames[self.i]
        self.i += 1
        rel = self._lap + t - self.frames[0][0]
        if self._t0 is None:
            self._t0 = time.time() - rel
        return self._decode(msg), self._t0 + rel

    def close(self):
        pass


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


def open_source(
    kind: str,
    path: str = "",
    device: str = "/dev/video0",
    loop: bool = False,
    bag_topic: str = "/wbrd/camera/compressed",
    **v4l2,
):
    if kind == "folder":
        return FolderSource(path, loop)
    if kind == "bag":
        return BagSource(path, bag_topic, loop)
    if kind == "video":
        return VideoSource(path, loop)
    if kind == "v4l2":
        return V4L2Source(device, **v4l2)
    raise SourceError(f"unknown source {kind!r} (v4l2 | video | folder | bag | topic)")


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
