"""The board emulator's camera (``wbrd_board_emulator --joint-states``): publishes the
emulated joint angles on ``joint_states`` as the camera node would (the real board has no
encoders; bring-up reads the joints from the camera). Thin: one publisher, no executor (it
only publishes), its own context so the emulator keeps its signal handlers."""

from __future__ import annotations

import time

import rclpy
from rclpy.signals import SignalHandlerOptions

from wbrd_common import contract
from wbrd_common import ros as wros


class EmulatorCamera:
    def __init__(self):
        self.context = rclpy.Context()
        rclpy.init(context=self.context, signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node(
            "wbrd_emulator_camera", namespace=contract.NAMESPACE, context=self.context
        )
        self.pub = wros.create_pub(self.node, "joint_states")

    def publish(self, q) -> None:
        self.pub.publish(wros.joint_state(wros.sec_to_stamp(time.time()), position=q))

    def close(self) -> None:
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)
