"""The board emulator's camera (``wbrd_board_emulator --joint-states``): publishes the
emulated joint angles on ``joint_states`` as the camera node would (the real board has no
encoders; bring-up reads the joints from the camera). Thin: one publisher, no executor (it
only publishes).

It publishes from a process of its own. A DDS write can hold its caller for a third of a
second — measured 0.29-0.32 s on the first write after the hw graph's readers matched, the
emulator started from a plain shell with Fast DDS's defaults, as the README's "without
hardware" block does (4 of 6 tries) — and rclpy keeps the GIL while it waits. With the
publisher in the emulator's own process that stalled the emulated board's loop past its
250 ms watchdog: the bridge saw "no telemetry from the board for 0.3 s" and the controller
a board fault before the gait had begun. The board's loop now hands each sample (stamp, q)
to the camera process through a pipe and never waits on DDS; the stamp is taken in the
board's loop, so a late publish still carries the time the angles were sampled.
"""

from __future__ import annotations

import multiprocessing
import signal
import time
from typing import Sequence


def _serve(conn) -> None:
    """The camera process: one ROS node, one publisher, one sample per message from the
    emulator's loop; ends when the emulator closes the pipe (or dies)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the emulator ends us (pipe closed), not Ctrl-C
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    from wbrd_common import contract
    from wbrd_common import ros as wros

    context = rclpy.Context()
    rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node("wbrd_emulator_camera", namespace=contract.NAMESPACE, context=context)
    pub = wros.create_pub(node, "joint_states")
    try:
        while True:
            try:
                stamp, q = conn.recv()
            except (EOFError, OSError):
                break
            pub.publish(wros.joint_state(wros.sec_to_stamp(stamp), position=q))
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=context)


class EmulatorCamera:
    def __init__(self):
        ctx = multiprocessing.get_context("spawn")  # a fresh interpreter: no state of ours forked
        recv_end, self._send = ctx.Pipe(duplex=False)
        self._proc = ctx.Process(target=_serve, args=(recv_end,), name="wbrd_emulator_camera", daemon=True)
        self._proc.start()
        recv_end.close()

    def publish(self, q: Sequence[float]) -> None:
        """Hand one sample to the camera process, stamped now (a few hundred bytes: the
        pipe's buffer holds seconds of them, so this does not wait on a slow publish)."""
        try:
            self._send.send((time.time(), [float(v) for v in q]))
        except OSError:  # the camera process is gone: the board goes on (nothing publishes)
            pass

    def close(self) -> None:
        self._send.close()  # the camera process sees the end of the pipe and stops
        self._proc.join(5.0)
        if self._proc.is_alive():
            self._proc.terminate()
            self._proc.join(5.0)
