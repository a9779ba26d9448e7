"""wbrd_camera: marker-centroid joint angles from the camera (paper Algorithm 1 done right).

Thin node around wbrd_vision.pipeline (pure). Sources (parameter ``source``):

* ``topic`` (default in the graph): sensor_msgs/Image on ``camera/image_raw`` (the twin's
  rgb8 frames; bgr8/rgba8/bgra8 accepted too);
* ``v4l2``: a camera (``device``), fixed exposure and white balance, frame queue of 1;
* ``video``: a file (``path``), played at its own rate and stamps (the file's frame times;
  ``fps`` when the file has none); ``folder``: images in ``path`` (sorted), at ``fps``;
* ``bag``: a recorded bag's image topic (``path``, ``bag_topic``: camera/compressed or
  camera/image_raw), played at its own stamps like a video.

Publishes, per input frame, exactly one ``joint_states`` (sensor_msgs/JointState, joint_1..
joint_5 rear -> front, rad, NaN = not trusted) stamped with the frame's capture time (the
image header stamp for ``topic``), even when every joint is NaN: the controller is frame-driven
and the twin waits for one command per frame. With a homography (calibration) also ``camera/advance`` per frame (std_msgs/Float64, m: the
mid-point of the end markers toward +x since the first frame both were seen; NaN when not;
the hardware's ``sim/advance``). With ``frames_every`` N > 0 every Nth measured frame goes out
on ``camera/compressed`` (sensor_msgs/CompressedImage, PNG or JPEG, the frame's stamp) for
the bag (a re-vision: ``wbrd_angles --bag``). Optional ``camera/overlay`` (``overlay: true``),
``/diagnostics`` every ``diagnostics_period`` (fps, detection rate, valid joints, latency).
Subscribes to the controller's ``reference`` (``reference_hint``): the last one, moved on by its
rate to the frame's stamp, is the prior of a joint rebuilt from a hidden marker (the pipeline's
``hint``); it never changes a joint whose three markers are seen.
A frame that cannot be decoded or used (any encoding, size, content), or any exception in the
core, gets an all-NaN joint_states (the safe answer), a logged error and the reason in
/diagnostics (``last_error``, ``last_reason``); the node keeps running.
"""

from __future__ import annotations

import time
from typing import Any, Dict, List, Optional

import cv2
import numpy as np
from diagnostic_msgs.msg import DiagnosticStatus
from rclpy.node import Node
from rclpy.time import Time

from wbrd_common import ros as wros
from wbrd_common.config import ConfigError, load_param_file, merge

from .floor import AdvanceMeter
from .hint import ReferenceHint
from .literal import literal_angles
from .params import NODE_NAME, VisionConfig, VisionMethod, VisionParams, vision_config
from .pipeline import MarkerPipeline

# the Image conversions live in wbrd_common.ros (the twin uses them too)
image_to_rgb = wros.image_to_rgb
rgb_to_image = wros.rgb_to_image


class CameraNode(Node):
    def __init__(self):
        super().__init__(NODE_NAME)
        cv2.setNumThreads(1)  # shared 2-core box: threads add jitter, not speed, at these sizes
        typed, _ = wros.declare_typed(self, VisionParams)
        self.params: Dict[str, Any] = wros.declared_nested(self)
        if typed.calibration_file:
            self.params = merge(self.params, load_param_file(typed.calibration_file, NODE_NAME))
        self.cfg = VisionConfig.from_params(self.params)
        self.calib_text = calibration_text(typed.calibration_file, self.cfg.calibration)
        v = vision_config(self.params)
        self.method = VisionMethod(v.method)
        self.pipe = MarkerPipeline(self.cfg)
        self.pub_js = wros.create_pub(self, "joint_states")
        self.pub_overlay = wros.create_pub(self, "camera/overlay") if v.overlay else None
        self.advance = AdvanceMeter(self.cfg.calibration)  # distance on the floor (homography)
        self.pub_advance = wros.create_pub(self, "camera/advance") if self.advance.enabled else None
        self.frames_every = v.frames_every
        self.frames_ext = ".png" if v.frames_format == "png" else ".jpg"
        self.frames_opts = (
            [] if v.frames_format == "png" else [cv2.IMWRITE_JPEG_QUALITY, v.frames_jpeg_quality]
        )
        self.pub_frames = wros.create_pub(self, "camera/compressed") if v.frames_every else None
        self.n_measured = 0  # frames measured (the decimation counter of camera/compressed)
        self.pub_diag = wros.create_pub(self, "/diagnostics")
        self.source_kind = v.source
        self.hint = ReferenceHint(v.reference_max_age)  # the prior of a rebuilt joint
        if v.reference_hint:
            self.sub_ref = wros.create_sub(self, "reference", self._on_reference)
        self.src = None
        self._clock_offset: Optional[int] = None  # ns, this clock - wall clock (recordings)
        if self.source_kind == "topic":
            self.sub = wros.create_sub(self, "camera/image_raw", self._on_image)
        else:
            from .sources import SourceError, open_source

            try:
                self.src = open_source(
                    self.source_kind,
                    path=v.path,
                    device=v.device,
                    loop=v.loop,
                    bag_topic=v.bag_topic,
                    **(
                        {
                            "width": v.frame_width,
                            "height": v.frame_height,
                            "fps": v.fps,
                            "exposure": v.exposure,
                            "white_balance": v.white_balance,
                            "gain": v.gain if v.gain >= 0 else None,
                        }
                        if self.source_kind == "v4l2"
                        else {}
                    ),
                )
            except SourceError as exc:
                raise ConfigError(str(exc)) from exc
            # a calibration made for another frame size or camera is refused before any frame
            self.cfg.calibration.check(
                self.src.frame_size(), getattr(self.src, "name", ""), typed.calibration_file
            )
            if self.source_kind == "v4l2":
                from .sources import controls_text

                accepted = controls_text(self.src.controls)
                refused = "REFUSED" in accepted
                log = self.get_logger().warning if refused else self.get_logger().info
                log(f"wbrd_camera: V4L2 {v.device} ({self.src.name or '?'}) controls: {accepted}")
            # a video plays at its own rate (its stamps keep the file's spacing in any case)
            rate = (
                float(getattr(self.src, "fps", 0.0) or 0.0) if self.source_kind in ("video", "bag") else 0.0
            )
            self.create_timer(1.0 / (rate if 0.0 < rate <= 1000.0 else v.fps), self._on_timer)
        self._stats_reset()
        self._last_answer: Optional[tuple] = None  # (stamp, angles) of the last frame processed
        self.n_repeated = 0  # frames received again with the stamp just answered
        self.total_frames = 0
        self._last_error = ""
        self._reason = ""
        self.create_timer(v.diagnostics_period, self._publish_diagnostics)
        self.get_logger().info(
            f"wbrd_camera: source={self.source_kind} method={self.method.value} "
            f"overlay={bool(self.pub_overlay)} calibration={self.calib_text}"
        )

    # ------------------------------------------------------------------ frames
    def _on_image(self, msg) -> None:
        key = (msg.header.stamp.sec, msg.header.stamp.nanosec)
        if self._last_answer is not None and self._last_answer[0] == key:
            # the same frame again (the twin re-sends a measurement whose answer was late):
            # the same answer, and the pipeline's tracking state does not see the frame twice
            self.pub_js.publish(wros.joint_state(msg.header.stamp, position=self._last_answer[1]))
            self.n_repeated += 1
            return
        try:
            rgb = image_to_rgb(msg)
        except Exception as exc:  # noqa: BLE001 - any undecodable frame: NaN answer, logged
            self._error(f"image not usable: {exc}")
            rgb = None
        self._handle(rgb, msg.header)

    def _on_reference(self, msg) -> None:
        try:
            x = wros.joint_arrays(msg, "position")
            xb = wros.joint_arrays(msg, "velocity")
        except wros.ContractError as exc:
            self._error(f"reference ignored: {exc}")
            return
        self.hint.update(wros.stamp_to_sec(msg.header.stamp), x, xb)

    def _on_timer(self) -> None:
        fr = self.src.read()
        if fr is None:
            self.get_logger().info("source finished", once=True)
            return
        rgb, t_cap = fr
        from std_msgs.msg import Header

        now = self.get_clock().now()
        if self.source_kind in ("video", "bag"):
            # a recording keeps its own spacing: its frame times on this clock through one
            # offset taken at the first frame (a per-frame offset would carry the jitter of
            # reading two clocks on a loaded machine)
            if self._clock_offset is None:
                self._clock_offset = now.nanoseconds - int(time.time() * 1e9)
            ns = self._clock_offset + int(round(t_cap * 1e9))
        else:
            ns = now.nanoseconds - int(max(time.time() - t_cap, 0.0) * 1e9)  # never from the future
        stamp = Time(nanoseconds=ns, clock_type=now.clock_type)
        self._handle(rgb, Header(stamp=stamp.to_msg(), frame_id="camera"))

    def _handle(self, rgb: Optional[np.ndarray], header) -> None:
        t0 = time.perf_counter()
        angles = np.full(5, np.nan)
        m = None
        raw = rgb  # the frame as received (recorded on camera/compressed)
        if rgb is not None and self.cfg.calibration.image_size not in (None, rgb.shape[1::-1]):
            # a topic frame of another size than the calibration's: NaN, never a wrong angle
            self._error(f"frame {rgb.shape[1]}x{rgb.shape[0]} is not the calibration's {self.calib_text}")
            rgb = None
        if rgb is not None:
            try:
                if self.method is VisionMethod.LITERAL:
                    angles = literal_angles(rgb, self.cfg)[0]
                else:
                    m = self.pipe.process(
                        rgb, hint=self.hint.at(wros.stamp_to_sec(header.stamp))
                    )  # never raises: NaN + reason
                    angles = m.angles
                    self._reason = m.reason
                    self.n_rebuilt += int(np.count_nonzero(m.rebuilt))
                    if self.pipe.seg.lighting:
                        self.n_lighting += 1
                        self._lighting = self.pipe.seg.lighting
                    if m.reason.startswith(("bad image", "internal error")):
                        self._error(m.reason)
            except Exception as exc:  # noqa: BLE001 - the node survives any frame (issue 13)
                angles = np.full(5, np.nan)
                self._error(f"vision failed on a frame: {type(exc).__name__}: {exc}")
        angles = np.asarray(angles, float)
        if angles.shape != (5,):
            angles = np.full(5, np.nan)
        self.pub_js.publish(wros.joint_state(header.stamp, position=angles))
        if self.pub_advance is not None:
            from std_msgs.msg import Float64

            adv = self.advance.update(m.points) if m is not None else float("nan")
            self.pub_advance.publish(Float64(data=float(adv)))
        self._last_answer = ((header.stamp.sec, header.stamp.nanosec), angles)
        if self.pub_frames is not None and raw is not None and self.n_measured % self.frames_every == 0:
            self._publish_frame(raw, header)  # after the answer: the controller does not wait for it
        self.n_measured += 1
        dt = time.perf_counter() - t0
        self.n_frames += 1
        self.total_frames += 1
        self.n_all_valid += int(np.all(np.isfinite(angles)))
        self.n_valid_joints += int(np.count_nonzero(np.isfinite(angles)))
        self.proc_ms.append(dt * 1e3)
        try:
            age = self.get_clock().now() - Time.from_msg(header.stamp, clock_type=self.get_clock().clock_type)
            self.age_ms.append(age.nanoseconds * 1e-6)
        except (TypeError, ValueError):
            pass
        if self.pub_overlay is not None and rgb is not None and m is not None:
            from .overlay import draw_overlay

            self.pub_overlay.publish(rgb_to_image(draw_overlay(rgb, m), header))

    def _publish_frame(self, rgb: np.ndarray, header) -> None:
        from sensor_msgs.msg import CompressedImage

        try:
            ok, buf = cv2.imencode(self.frames_ext, cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR), self.frames_opts)
        except cv2.error as exc:
            self._error(f"frame not encoded: {exc}")
            return
        if ok:
            fmt = f"rgb8; {self.frames_ext[1:].replace('jpg', 'jpeg')} compressed bgr8"
            self.pub_frames.publish(CompressedImage(header=header, format=fmt, data=buf.tobytes()))

    def _error(self, text: str) -> None:
        self._last_error = text
        self.get_logger().error(text, throttle_duration_sec=2.0)

    # ------------------------------------------------------------------ diagnostics
    def _stats_reset(self) -> None:
        self.n_frames = 0
        self.n_all_valid = 0
        self.n_valid_joints = 0
        self.proc_ms: List[float] = []
        self.age_ms: List[float] = []
        self.n_rebuilt = 0
        self.n_lighting = 0  # frames whose lighting left what the white balance corrects
        self._lighting = ""
        self._t_stats = time.monotonic()

    def _publish_diagnostics(self) -> None:
        period = max(time.monotonic() - self._t_stats, 1e-6)
        n = self.n_frames
        rate = self.n_all_valid / n if n else 0.0
        vals = {
            "source": self.source_kind,
            "method": self.method.value,
            "frames": self.total_frames,
            "repeated_frames": self.n_repeated,  # same stamp again: answered from the last result
            "fps": f"{n / period:.2f}",
            "detection_rate": f"{rate:.3f}",
            "valid_joint_fraction": f"{self.n_valid_joints / (5 * n):.3f}" if n else "0",
            "processing_ms_median": f"{np.median(self.proc_ms):.3f}" if self.proc_ms else "nan",
            "latency_ms_median": f"{np.median(self.age_ms):.3f}" if self.age_ms else "nan",
            "full_frame_searches": self.pipe.full_frames,
            "last_error": self._last_error,
            "last_reason": self._reason,  # why joints were NaN in the last frame
            "reconstructed_markers": self.n_rebuilt,  # rebuilt hidden markers this period
            "reference_hint": self.hint.known,  # a controller reference has arrived
            "white_balance": " ".join(f"{g:.3f}" for g in self.pipe.seg.gains),
            "lighting_out_of_range": self.n_lighting,  # frames this period
            "lighting": self._lighting,
        }
        if n == 0:
            level, msg = DiagnosticStatus.WARN, "no frames"
        elif self.n_lighting and rate < 1.0:
            level, msg = DiagnosticStatus.WARN, f"lighting out of the calibrated range: {self._lighting}"
        elif rate >= 0.9:
            level, msg = DiagnosticStatus.OK, "tracking"
        elif rate > 0.0:
            level, msg = DiagnosticStatus.WARN, "some joints not trusted"
        else:
            level, msg = DiagnosticStatus.ERROR, "no complete chain seen"
        self.pub_diag.publish(wros.diagnostic_array(self, level, msg, vals))
        self._stats_reset()

    def close(self) -> None:
        if self.src is not None:
            self.src.close()


def calibration_text(path: str, c) -> str:
    """'<path> (640x480, camera 'X': intrinsics, homography, zero offsets, white balance)' or '-'."""
    if not path:
        return "-"
    parts = [
        name
        for name, on in (
            ("intrinsics", c.camera_matrix is not None),
            ("homography", c.homography is not None),
            ("zero offsets", bool(np.any(c.zero_offsets))),
            ("white balance", not np.allclose(c.white_balance, 1.0)),
        )
        if on
    ]
    size = f"{c.image_size[0]}x{c.image_size[1]}" if c.image_size else "any size"
    cam = f", camera {c.camera_name!r}" if c.camera_name else ""
    return f"{path} ({size}{cam}: {', '.join(parts) or 'nothing calibrated'})"


def main(args=None):
    raise SystemExit(
        wros.spin_node(CameraNode, args=args, node_help=wros.NodeHelp(NODE_NAME, __doc__, VisionParams))
    )


if __name__ == "__main__":
    main()
