"""The launcher's side of the nodes' lifeline: the variables naming this launcher, put in
the environment of every node it starts. The node side (the watching thread every node
runs) is ``wbrd_common.lifeline``, whose variable names and start-time reading this uses.
Pure (no rclpy).
"""

from __future__ import annotations

import os
from typing import Dict, Optional

from wbrd_common.lifeline import ENV_PID, ENV_START, process_start_time


def launcher_env(pid: Optional[int] = None) -> Dict[str, str]:
    """The variables naming launcher ``pid`` (default: this process) for its nodes."""
    pid = os.getpid() if pid is None else pid
    start_time = process_start_time(pid)
    if start_time is None:
        raise ProcessLookupError(f"process {pid} does not exist")
    return {ENV_PID: str(pid), ENV_START: start_time}
