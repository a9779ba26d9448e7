"""wbrd_camera as its own process over DDS (topic source): one joint_states per image with the
image's stamp (also all-NaN for an undecodable image), overlay, diagnostics, clean exit."""

import math

import numpy as np
import pytest

from graph_util import NodeProcess, RosHarness, wait_for
from twin_render import TwinCamera

DOMAIN = 80


@pytest.mark.graph
def test_node_publishes_one_stamped_joint_state_per_image(tmp_path):
    from builtin_interfaces.msg import Time
    from diagnostic_msgs.msg import DiagnosticArray
    from sensor_msgs.msg import Image, JointState

    from wbrd_common import ros as wros

    cam = TwinCamera()
    q = np.radians([-20.0, 0.0, 40.0, 0.0, -20.0])
    rgb = cam.render(q)
    cam.close()
    node = NodeProcess(
        "wbrd_vision",
        "wbrd_camera",
        ["--ros-args", "-r", "__ns:=/wbrd", "-p", "overlay:=true", "-p", "diagnostics_period:=0.5"],
        DOMAIN,
        tmp_path,
    )
    ros = RosHarness(DOMAIN)
    try:
        got, overlays, diags = [], [], []
        pub = wros.create_pub(ros.node, "camera/image_raw")
        sub = wros.create_sub(ros.node, "joint_states", got.append)
        sub2 = wros.create_sub(ros.node, "camera/overlay", overlays.append)
        sub3 = ros.node.create_subscription(  # noqa: F841 (kept alive for the test)
            DiagnosticArray, "/diagnostics", diags.append, 10
        )
        wait_for(
            lambda: (
                pub.get_subscription_count() >= 1
                and sub.get_publisher_count() >= 1
                and sub2.get_publisher_count() >= 1
            ),
            30,
            ros.spin,
            f"matching\n{node.log()}",
        )

        def image(sec, data=rgb, enc="rgb8"):
            m = Image()
            m.header.stamp = Time(sec=sec, nanosec=345)
            m.height, m.width = data.shape[:2]
            m.encoding = enc
            m.step = m.width * (3 if enc == "rgb8" else 1)
            m.data = data.tobytes()
            return m

        pub.publish(image(12))
        wait_for(lambda: len(got) >= 1, 20, ros.spin, f"joint_states\n{node.log()}")
        js = got[0]
        assert isinstance(js, JointState)
        assert (js.header.stamp.sec, js.header.stamp.nanosec) == (12, 345)
        assert list(js.name) == [f"joint_{i}" for i in range(1, 6)]
        assert np.degrees(np.asarray(js.position)) == pytest.approx(np.degrees(q), abs=1.5)
        # an image the node cannot use still gets its (all-NaN) answer, with its stamp
        pub.publish(image(13, rgb[..., 0].copy(), "mono8"))
        wait_for(lambda: len(got) >= 2, 20, ros.spin, "NaN joint_states")
        assert got[1].header.stamp.sec == 13 and all(math.isnan(x) for x in got[1].position)
        # every kind of unusable frame (issue 13): NaN answer with its stamp, the node lives on
        bad = [
            (np.zeros_like(rgb), "rgb8"),
            (np.full_like(rgb, 255), "rgb8"),
            (np.random.default_rng(1).integers(0, 256, rgb.shape, dtype=np.uint8), "rgb8"),
            (rgb[:8, :8].copy(), "rgb8"),
            (rgb, "yuv422"),
            (rgb[:, :, 0].copy(), "rgb8"),
        ]
        for i, (data, enc) in enumerate(bad):
            m = image(100 + i, data, enc)
            if i == len(bad) - 1:
                m.step = m.width * 3  # claims rgb8 but has a third of the bytes
            pub.publish(m)
            wait_for(
                lambda: len(got) >= 3 + i, 20, ros.spin, f"NaN joint_states for bad frame {i}\n{node.log()}"
            )
            assert got[-1].header.stamp.sec == 100 + i and all(math.isnan(x) for x in got[-1].position)
            assert node.proc.poll() is None, node.log()
        got[:] = got[:2]
        for s in range(14, 19):  # lock-step, as with the twin: frame, answer, frame
            pub.publish(image(s))
            wait_for(lambda: len(got) >= s - 11, 20, ros.spin, "one joint_states per frame")
        for _ in range(10):
            ros.spin(0.05)
        assert [m.header.stamp.sec for m in got] == list(range(12, 19))
        wait_for(
            lambda: (
                overlays
                and diags
                and any(kv.key == "detection_rate" for d in diags for st in d.status for kv in st.values)
            ),
            20,
            ros.spin,
            "overlay + diagnostics",
        )
        assert overlays[0].header.stamp.sec == 12 and overlays[0].encoding == "rgb8"
        assert node.proc.poll() is None, node.log()
    finally:
        ros.close()
        rc = node.stop()
    assert rc == 0, node.log()


@pytest.mark.graph
def test_node_folder_source_with_calibration_file(tmp_path):
    """source=folder (looping): joint_states stamped at capture (increasing), the calibration
    file's zero offsets applied."""
    import cv2

    from wbrd_common import ros as wros
    from wbrd_vision.calibration import write_calibration

    cam = TwinCamera()
    folder = tmp_path / "frames"
    folder.mkdir()
    q = np.radians([-10.0, 5.0, 20.0, -5.0, -10.0])
    for i in range(4):
        cv2.imwrite(str(folder / f"f{i}.png"), cv2.cvtColor(cam.render(q), cv2.COLOR_RGB2BGR))
    cam.close()
    calib = tmp_path / "calib.yaml"
    write_calibration(calib, {"zero_offsets_deg": [1.0, 2.0, 3.0, 4.0, 5.0]})
    node = NodeProcess(
        "wbrd_vision",
        "wbrd_camera",
        [
            "--ros-args",
            "-r",
            "__ns:=/wbrd",
            "-p",
            "source:=folder",
            "-p",
            f"path:={folder}",
            "-p",
            "fps:=10.0",
            "-p",
            "loop:=true",
            "-p",
            f"calibration_file:={calib}",
        ],
        DOMAIN + 1,
        tmp_path,
    )
    ros = RosHarness(DOMAIN + 1)
    try:
        got = []
        wros.create_sub(ros.node, "joint_states", got.append)
        wait_for(lambda: len(got) >= 6, 30, ros.spin, f"joint_states from the folder\n{node.log()}")
        t = [m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in got]
        assert np.all(np.diff(t) > 0)
        want = np.degrees(q) - [1.0, 2.0, 3.0, 4.0, 5.0]
        assert np.degrees(np.asarray(got[-1].position)) == pytest.approx(want, abs=1.5)
    finally:
        ros.close()
        rc = node.stop()
    assert rc == 0, node.log()


def test_image_message_conversion():
    """sensor_msgs/Image <-> numpy without cv_bridge: encodings, row padding, bad input."""
    from sensor_msgs.msg import Image

    from wbrd_vision.camera_node import image_to_rgb, rgb_to_image

    rgb = np.random.default_rng(0).integers(0, 255, (5, 7, 3), dtype=np.uint8)
    msg = rgb_to_image(rgb, Image().header)
    assert msg.encoding == "rgb8" and np.array_equal(image_to_rgb(msg), rgb)
    pad = Image(height=5, width=7, encoding="bgr8", step=24)
    pad.data = np.pad(rgb[..., ::-1], ((0, 0), (0, 1), (0, 0))).reshape(5, 24).tobytes()
    assert np.array_equal(image_to_rgb(pad), rgb)
    rgba = Image(height=5, width=7, encoding="rgba8", step=28)
    rgba.data = np.dstack([rgb, np.full((5, 7), 255, np.uint8)]).tobytes()
    assert np.array_equal(image_to_rgb(rgba), rgb)
    with pytest.raises(ValueError, match="encoding"):
        image_to_rgb(Image(height=5, width=7, encoding="mono8", step=7, data=bytes(35)))
    with pytest.raises(ValueError, match="do not fit"):
        image_to_rgb(Image(height=5, width=7, encoding="rgb8", step=21, data=bytes(20)))


@pytest.mark.graph
def test_node_takes_the_controllers_reference_as_the_prior_of_a_hidden_joint(tmp_path):
    """Marker 3 hidden while joint 3 swings through the straight pose (+15 -> -15 deg): without
    a reference the joint's sign is lost in the straight zone and joints 2-4 are NaN from then
    on; with the controller's reference published (x* = truth + 0.5 deg, x_b* its rate, stamped
    with the frame before, as the controller does) every frame's five joints are valid and
    within 1 deg, through DDS, and diagnostics say a reference arrived."""
    from diagnostic_msgs.msg import DiagnosticArray

    import synth
    from synth import Effects, err_deg, render
    from wbrd_common import ros as wros

    W, H, S, n, dt = 640, 480, 700.0, 21, 0.05
    node = NodeProcess(
        "wbrd_vision", "wbrd_camera", ["--ros-args", "-r", "__ns:=/wbrd"], DOMAIN + 1, tmp_path
    )
    ros = RosHarness(DOMAIN + 1)
    rng = np.random.default_rng(3)
    r = synth.ROBOT.marker_radius * S

    def motion():
        out = []
        for i in range(n):
            th = np.radians([20.0, -30.0, 15.0 - 30.0 * i / (n - 1), 25.0, -15.0])
            p = synth.chain_points(th, (0, 0), 0.0, S)
            p += np.array([W, H]) / 2 - (p.min(axis=0) + p.max(axis=0)) / 2
            occ = None if i < 3 else [("ellipse", p[3, 0], p[3, 1], 1.6 * r, 1.6 * r, 0.0, (120.0,) * 3)]
            out.append((th, render(p, th, 1, W, H, S, rng, Effects(), occluders=occ).image))
        return out

    frames = motion()
    try:
        got, diags = [], []
        pub = wros.create_pub(ros.node, "camera/image_raw")
        ref = wros.create_pub(ros.node, "reference")
        sub = wros.create_sub(ros.node, "joint_states", got.append)
        sub2 = ros.node.create_subscription(  # noqa: F841 (kept alive for the test)
            DiagnosticArray, "/diagnostics", diags.append, 10
        )
        wait_for(
            lambda: (
                pub.get_subscription_count() >= 1
                and ref.get_subscription_count() >= 1
                and sub.get_publisher_count() >= 1
            ),
            30,
            ros.spin,
            f"matching\n{node.log()}",
        )
        errs = {}
        for run, with_ref in enumerate((False, True)):
            e = []
            for i, (th, img) in enumerate(frames):
                t = 100.0 * (run + 1) + i * dt
                if with_ref and i > 0:
                    rate = (th - frames[i - 1][0]) / dt
                    ref.publish(
                        wros.joint_state(wros.sec_to_stamp(t - dt), frames[i - 1][0] + np.radians(0.5), rate)
                    )
                    ros.spin(0.05)
                stamp = wros.sec_to_stamp(t)
                pub.publish(wros.rgb_to_image(img, stamp=stamp))
                k = len(got)
                wait_for(lambda: len(got) > k, 20, ros.spin, f"joint_states {run} {i}\n{node.log()}")
                assert (got[-1].header.stamp.sec, got[-1].header.stamp.nanosec) == (stamp.sec, stamp.nanosec)
                e.append(err_deg(np.asarray(got[-1].position), th))
            errs[with_ref] = np.array(e)[3:]
        without, with_ = errs[False], errs[True]
        print(
            "hidden joint 3 error without / with the reference (deg):",
            np.round(without[:, 2], 2),
            np.round(with_[:, 2], 2),
        )
        assert np.isnan(without[-5:, 1:4]).all()  # sign lost: NaN, never the mirror branch
        assert np.nanmax(without) <= 5.0
        assert np.isfinite(with_).all() and with_.max() <= 1.0, with_
        wait_for(
            lambda: any(
                kv.key == "reference_hint" and kv.value == "True"
                for d in diags
                for st in d.status
                for kv in st.values
            ),
            20,
            ros.spin,
            "diagnostics reference_hint",
        )
    finally:
        ros.close()
        rc = node.stop()
    assert rc == 0, node.log()
