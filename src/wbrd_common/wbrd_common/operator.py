"""The operator's operations (the console ``wbrd_ctl`` and the Foxglove bridge's advertised
services both call these, so what "e-stop" means is written once). Pure data.

Each operation is a sequence of std_srvs/Trigger calls ``(node, service)`` made in order on
the graph's namespace (:data:`wbrd_common.contract.NAMESPACE`), i.e. the service
``<NAMESPACE>/<node>/<service>``. A node that is not part of the running graph (the sim
graph has no bridge) is skipped and said so; a call that is refused or times out fails the
operation.

* ``estop`` latches the e-stop at the bridge first (its e-stop frame reaches the board:
  PWM 0, pumps holding, latched across a board restart) and then in the controller's
  supervisor (safe_stop, latched until reset).
* ``reset`` clears both latches in the reverse order of what they protect: the bridge's
  (refused while the board still reads its e-stop input), then the supervisor's.
* ``arm`` / ``start``: nothing moves in hw mode before an explicit arm, then a start.
* ``stop``: the supervisor's safe stop (duty 0, both pumps holding).
"""

from __future__ import annotations

from typing import Dict, Tuple

Call = Tuple[str, str]  # (node name, service name)

OPERATIONS: Dict[str, Tuple[Call, ...]] = {
    "arm": (("wbrd_controller", "arm"),),
    "start": (("wbrd_controller", "start_gait"),),
    "stop": (("wbrd_controller", "stop"),),
    "estop": (("wbrd_bridge", "estop"), ("wbrd_controller", "estop")),
    "reset": (("wbrd_bridge", "estop_reset"), ("wbrd_controller", "reset")),
}


def service_name(namespace: str, call: Call) -> str:
    """The absolute service name of ``call`` in ``namespace`` ("/wbrd" -> "/wbrd/node/srv")."""
    node, srv = call
    ns = namespace.rstrip("/")
    return f"{ns}/{node}/{srv}"
