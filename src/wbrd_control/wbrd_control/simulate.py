"""Closed-loop walk of the pure controller on the planar model (tests and benchmarks).

Lock-step as in the twin, through the one controller loop (``wbrd_control.loop``):
measurement k (stamp t_k, optional noise) -> one command ->
held for one period -> next measurement. The anchored plant is re-anchored (reset map of
its state) when the pumps release; during the overlap the old anchor keeps holding.
The world pose follows the anchor: mode a anchors the rear tip, mode b the front tip; the
mode-b chain is drawn from the front tip toward -x (mirror of its own frame).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Dict, List, Optional

import numpy as np

from wbrd_common.config import RobotConfig

from .controller import WbrdController, renumber
from .loop import ControllerLoop
from .modes import Anchor, SupervisorState
from .params import ControllerParams
from .planar_model import PlanarPlant


def default_disturbance(
    amplitude: float = 0.3, freq: float = 0.4, step: float = 0.25, t_step: float = 2.0, seed: int = 0
) -> Callable[[float, Anchor], np.ndarray]:
    """Body-numbering torque disturbance (N m): per-joint sinusoids + a step, in the plant's frame."""
    rng = np.random.default_rng(1000 + seed)
    phase = rng.uniform(0, 2 * np.pi, 5)
    gain = np.array([1.0, 0.8, 0.6, 0.8, 1.0])

    def dist(t: float, anchor: Anchor) -> np.ndarray:
        d = amplitude * gain * np.sin(2 * np.pi * freq * t + phase)
        if t >= t_step:
            d = d + step * np.array([1.0, -1.0, 1.0, -1.0, 1.0])
        return renumber(d, anchor)

    return dist


@dataclass
class WalkLog:
    t: List[float] = field(default_factory=list)
    mode: List[SupervisorState] = field(default_factory=list)
    delta: List[float] = field(default_factory=list)
    duty: List[np.ndarray] = field(default_factory=list)
    duty_unsat: List[np.ndarray] = field(default_factory=list)
    q_body: List[np.ndarray] = field(default_factory=list)
    ref_body: List[np.ndarray] = field(default_factory=list)
    rho: List[np.ndarray] = field(default_factory=list)
    points: List[np.ndarray] = field(default_factory=list)  # world x-z of the 7 points (rear..front)
    switches: List[Dict[str, Any]] = field(default_factory=list)
    transitions: List[Any] = field(default_factory=list)


class Placement:
    """World placement of the anchored chain: world = origin + R(alpha) (mirror * local).

    Mode a draws the chain from the rear tip toward +x, mode b from the front tip toward -x
    (mirror = -1 on x). At a switch the new placement is fitted to where the new anchor link
    is in the world just before (rotation + translation only): if the reset map of the state
    is right, the whole chain then coincides with its pre-switch pose.
    """

    def __init__(self, anchor: Anchor = Anchor.REAR, origin=(0.0, 0.0), alpha=0.0):
        self.anchor = Anchor(anchor)
        self.origin = np.asarray(origin, float)
        self.alpha = float(alpha)

    def apply(self, local: np.ndarray) -> np.ndarray:
        m = np.array([1.0 if self.anchor is Anchor.REAR else -1.0, 1.0])
        c, s = np.cos(self.alpha), np.sin(self.alpha)
        R = np.array([[c, -s], [s, c]])
        return self.origin + (local * m) @ R.T

    @classmethod
    def fit(cls, anchor: Anchor, local: np.ndarray, world_pair: np.ndarray) -> Placement:
        """Placement mapping local points 0, 1 (anchor tip, first joint) onto world_pair."""
        anchor = Anchor(anchor)
        m = np.array([1.0 if anchor is Anchor.REAR else -1.0, 1.0])
        v_loc = (local[1] - local[0]) * m
        v_w = world_pair[1] - world_pair[0]
        alpha = np.arctan2(v_w[1], v_w[0]) - np.arctan2(v_loc[1], v_loc[0])
        alpha = (alpha + np.pi) % (2 * np.pi) - np.pi
        a = cls(anchor, (0.0, 0.0), alpha)
        a.origin = world_pair[0] - a.apply(local[:1])[0]
        return a


def world_points(plant: PlanarPlant, placement: Placement) -> np.ndarray:
    """World x-z of the 7 points, rear tip first."""
    w = placement.apply(plant.chains[plant.mode].points(plant.q))
    return w if plant.mode is Anchor.REAR else w[::-1]


def free_end_contact(points: np.ndarray, anchor: Anchor, tol: float = 0.004) -> List[float]:
    """[rear_on_floor, front_on_floor, nan, nan] from the world points (anchored end: 1).

    The planar model has no floor: an end link whose lower end is within ``tol`` of the
    floor, or below it, counts as touching (a real floor would stop it there)."""
    rear = float(min(points[0, 1], points[1, 1]) < tol)
    front = float(min(points[-1, 1], points[-2, 1]) < tol)
    if anchor == Anchor.REAR:
        rear = 1.0
    else:
        front = 1.0
    return [rear, front, float("nan"), float("nan")]


def walk(
    params: ControllerParams,
    robot: RobotConfig,
    cycles: int = 1,
    seed: int = 0,
    noise: float = 0.002,
    mass_scale: float = 1.3,
    friction_scale: float = 1.5,
    disturbance: Optional[Callable] = "default",
    q0_body=None,
    max_time: Optional[float] = None,
    controller: Optional[WbrdController] = None,
    use_contact: bool = True,
    record_points: bool = True,
) -> Dict[str, Any]:
    """Walk ``cycles`` gait cycles (stops at idle or safe stop); returns metrics and the log."""
    ctrl = controller or WbrdController(params, robot)
    if disturbance == "default":
        disturbance = default_disturbance(seed=seed)
    q0 = np.zeros(5) if q0_body is None else np.asarray(q0_body, float)
    plant = PlanarPlant(
        robot, mass_scale=mass_scale, friction_scale=friction_scale, disturbance=disturbance, q=q0.copy()
    )
    rng = np.random.default_rng(seed)
    T = robot.control_period
    if max_time is None:
        max_time = 2 * cycles * (ctrl.sup.cfg.ts + ctrl.sup.cfg.overlap) + 2.0
    log = WalkLog()
    placement = Placement(Anchor.REAR)
    t = 0.0
    err = ctrl.start_gait(cycles)
    if err:
        raise RuntimeError(err)
    # the planar model has no vacuum sensing (no sealed flags, no board): its floor contact
    # is the touch-down guard's input; the gait is started above, the loop decides the end
    loop = ControllerLoop(ctrl, auto_start=False, exit_when_done=True)
    while t <= max_time:
        pts = world_points(plant, placement)
        q_body = renumber(plant.q, plant.mode)
        y = q_body + noise * rng.standard_normal(5)
        floor = free_end_contact(pts, ctrl.anchor) if use_contact else None
        tick = loop.tick(t, y, steady=t, floor=floor)
        if tick.step is None:  # the step failed: the loop made it a safe stop
            raise RuntimeError(f"controller step failed at t = {t:.3f}: {tick.error}")
        res = tick.step
        log.transitions.extend(res.transitions)
        placement = _follow_pumps(plant, placement, res.pumps, t, log)
        log.t.append(t)
        log.mode.append(res.mode)
        log.delta.append(res.delta_norm)
        log.duty.append(res.duty)
        log.duty_unsat.append(res.duty_unsat)
        log.q_body.append(q_body)
        log.ref_body.append(res.reference[0])
        log.rho.append(res.estimate[2])
        if record_points:
            log.points.append(pts)
        if loop.exit is not None:
            break
        plant.step(renumber(res.duty, plant.mode), T)  # the planar model takes the unrounded duty
        t = round(t + T, 9)
    return _walk_metrics(ctrl, plant, placement, log, robot, t)


def _follow_pumps(plant: PlanarPlant, placement: Placement, pumps, t: float, log: WalkLog) -> Placement:
    """Re-anchor the plant when exactly one pump holds a different end (reset map of its
    state, world placement fitted to the new anchor link); logs the switch."""
    rear, front = pumps
    want = Anchor.REAR if (rear and not front) else Anchor.FRONT if (front and not rear) else plant.mode
    if want is plant.mode:
        return placement
    before = world_points(plant, placement)
    plant.switch(want)
    local = plant.chains[want].points(plant.q)
    pair = before[[-1, -2]] if want is Anchor.FRONT else before[[0, 1]]
    placement = Placement.fit(want, local, pair)
    after = world_points(plant, placement)
    log.switches.append(
        {
            "t": t,
            "to": want,
            "jump": float(np.abs(after - before).max()),
            "new_anchor_height": float(np.abs(pair[:, 1]).max()),
            "new_anchor_tilt_deg": float(np.degrees(placement.alpha)),
            "anchor_x": float(pair[0, 0]),
        }
    )
    return placement


def _walk_metrics(
    ctrl: WbrdController, plant: PlanarPlant, placement: Placement, log: WalkLog, robot: RobotConfig, t: float
) -> Dict[str, Any]:
    modes = np.array([str(m) for m in log.mode])
    d = np.array(log.delta)
    moving = np.isin(modes, ["a", "b"])
    duty = np.array(log.duty)
    pts_final = world_points(plant, placement)
    timed_out = any(tr.new is SupervisorState.SAFE_STOP for tr in log.transitions)
    completed = ctrl.sup.completed
    rms = float(np.sqrt(np.mean(d[moving] ** 2))) if moving.any() else float("nan")
    if not completed:
        rms = float("inf")
    q_body = np.array(log.q_body)
    return {
        "rms": rms,
        "energy": float(np.sum(duty**2)),
        "completed": completed,
        "safe_stop": timed_out,
        "advance": float(pts_final[0, 0]),
        "log": log,
        "max_abs_q_margin": float(np.min(np.minimum(q_body - robot.lower, robot.upper - q_body))),
        "controller": ctrl,
        "final_points": pts_final,
        "duration": t,
    }
