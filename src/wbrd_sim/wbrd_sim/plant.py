"""The WBRD twin's plant: the 6-link chain in pybullet DIRECT, vacuum pumps, force sensing,
DC-motor joints and the configured unmodelled dynamics. No rclpy.

* The URDF comes from ``wbrd_common.urdf.make_urdf`` (the controller's numpy nominal model
  is tested against it) with the plant's own masses/lengths (``errors.*_scale``) and the
  reflected rotor inertia ``J N^2``; loaded with ``URDF_USE_INERTIA_FROM_FILE`` and a
  floating base (the robot walks). link_1 (rear end) is the base.
* Vacuum pumps (paper sections 3, 6.1) with a vacuum model per cup (kPa below ambient,
  ``plant.pump.vacuum_*``), the quantity the robot's board senses:

  - the cup *rests on the floor* when its floor normal force exceeds ``contact_threshold``
    and its face is flat on it (end link tilt <= ``seal_tilt_deg``; a peeled cup is tilted);
  - pump on and resting (or already held): the vacuum rises to ``vacuum_level_kpa`` with
    time constant ``vacuum_tau``; pump on but open (in the air, tilted): it leaks away with
    the same constant; pump off: it vents with the same constant;
  - the cup *seals* when its vacuum reaches ``seal_on_kpa``: then a ``JOINT_FIXED``
    constraint to the world is created at the end link's *current* pose (no jump); pump off
    removes it at once. ``sealed()`` reports the sensor's view with hysteresis (on at
    ``seal_on_kpa``, off at ``seal_off_kpa``), as the board does;
  - seal loss: pulled off harder than ``pull_off_limit`` or pitched harder than
    ``peel_moment_limit`` opens the cup: constraint gone and vacuum 0 at once. It re-seals
    only by resting flat on the floor again for the time the vacuum needs to reach
    ``seal_on_kpa`` (``vacuum_tau`` ln(level / (level - seal_on)), 0.11 s with the defaults),
    so a load that keeps pulling it off (tilted, lifted) never lets it re-seal. (Before the
    vacuum model a peeled cup re-sealed on the next millisecond.)
* Force sensing (section 6.1: "a force sensing element ... to detect the moment when the
  ending section has touched the surface"): the normal force through each cup =
  floor contact normal forces + the vertical reaction of the pump constraint (negative =
  the suction pulls the floor).
* Joints: :class:`wbrd_sim.motor.MotorBank` (signed duty -> torque), pybullet's default
  velocity motors disabled (VELOCITY_CONTROL, force 0; only with the optional
  ``coulomb_model: constraint`` are they kept as a zero-velocity motor limited to the
  Coulomb friction torque, i.e. stiction), torques applied with TORQUE_CONTROL every
  physics step (1 kHz by default).
* Modelled command latency: :meth:`command` takes the sim time at which a duty applies.
"""

from __future__ import annotations

import math
import os
import tempfile
from collections import deque
from typing import Any, List, Mapping, Optional, Sequence, Tuple

import numpy as np
import pybullet as pb

from wbrd_common import contract
from wbrd_common.config import RobotConfig
from wbrd_common.urdf import base_height, make_urdf

from .motor import MotorBank, MotorErrors
from .params import SimParams, parse_pulses, sim_config
from .randomise import randomised

REAR, FRONT = contract.PUMP_REAR, contract.PUMP_FRONT


class Plant:
    """One twin in its own pybullet DIRECT client.

    ``sim``: the typed twin parameters (``wbrd_sim.params.SimParams``), ``robot`` the robot
    facts; :meth:`from_params` builds both from nested parameters
    (``wbrd_sim.params.load_sim_params()``, a node's declared parameters). ``seed`` overrides
    ``sim.seed``. With ``random.enabled`` the errors are drawn from their ranges (Monte
    Carlo). After construction the robot lies flat on the floor with the rear tip at x = 0,
    both pumps holding, t = 0.
    """

    @classmethod
    def from_params(cls, params: Mapping[str, Any], seed: Optional[int] = None) -> Plant:
        """The twin of nested parameters (the node boundary: validated here, typed after)."""
        return cls(sim_config(params), RobotConfig.from_params(params), seed)

    def __init__(self, sim: SimParams, robot: RobotConfig, seed: Optional[int] = None):
        cfg = randomised(sim) if sim.random.enabled else sim
        self.robot = robot
        self.cfg = cfg
        self.seed = int(cfg.seed if seed is None else seed)
        self.dt = 1.0 / float(self.robot.physics_rate)
        self.steps_per_tick = int(round(self.robot.control_period / self.dt))
        e = cfg.errors
        self.mass_scale = np.asarray(e.mass_scale, float)
        self.length_scale = np.asarray(e.length_scale, float)
        self.masses = self.robot.link_masses * self.mass_scale
        self.lengths = self.robot.link_lengths * self.length_scale
        self.motor_errors = MotorErrors(
            friction_scale=e.friction_scale,
            coulomb_scale=e.coulomb_scale,
            viscous_scale=e.viscous_scale,
            dead_zone=[e.dead_zone + d for d in e.joint_dead_zone],
            backlash=[math.radians(e.backlash_deg + b) for b in e.joint_backlash_deg],
            coulomb_model=cfg.plant.coulomb_model,
        )
        self.scheduled = parse_pulses(e.pulses)  # (joint, tau, start, duration, clock)
        self.pulse_rate = e.pulse_rate
        self.pulse_torque = e.pulse_torque
        self.pulse_duration = e.pulse_duration
        self.pulse_time = e.pulse_time
        self.pulse_joint = e.pulse_joint
        self.pulse_value = e.pulse_value
        self.jam_joint = e.jam_joint - 1  # body index, -1 = none
        self.jam_time = e.jam_time
        pp = cfg.plant.pump
        self.contact_threshold = pp.contact_threshold
        self.pump_max_force = pp.max_force
        self.pull_off_limit = pp.pull_off_limit
        self.peel_limit = pp.peel_moment_limit
        self.vacuum_level = pp.vacuum_level_kpa
        self.vacuum_tau = pp.vacuum_tau
        self.seal_on = pp.seal_on_kpa
        self.seal_off = pp.seal_off_kpa
        self.seal_tilt = math.radians(pp.seal_tilt_deg)
        if not 0.0 <= self.seal_off < self.seal_on <= self.vacuum_level:
            raise ValueError(
                f"plant.pump: need 0 <= seal_off_kpa ({self.seal_off}) < seal_on_kpa "
                f"({self.seal_on}) <= vacuum_level_kpa ({self.vacuum_level})"
            )
        self._leak = math.exp(-self.dt / self.vacuum_tau)  # per physics step
        self.cid = pb.connect(pb.DIRECT)
        self._build()
        self.reset()

    # ------------------------------------------------------------------ construction
    def _build(self) -> None:
        c = self.cid
        pb.resetSimulation(physicsClientId=c)
        pb.setPhysicsEngineParameter(
            fixedTimeStep=self.dt,
            numSolverIterations=self.cfg.plant.solver_iterations,
            deterministicOverlappingPairs=1,
            physicsClientId=c,
        )
        pb.setGravity(0, 0, -self.cfg.plant.gravity, physicsClientId=c)
        # Floor: collision plane + a grey slab for the camera (no texture, no checker).
        col = pb.createCollisionShape(pb.GEOM_PLANE, physicsClientId=c)
        vis = pb.createVisualShape(
            pb.GEOM_BOX,
            halfExtents=[5, 2, 0.005],
            visualFramePosition=[0, 0, -0.005],
            rgbaColor=[0.55, 0.55, 0.55, 1],
            physicsClientId=c,
        )
        self.floor = pb.createMultiBody(0, col, vis, physicsClientId=c)
        mu = self.cfg.plant.floor_friction
        pb.changeDynamics(self.floor, -1, lateralFriction=mu, physicsClientId=c)
        urdf = make_urdf(
            self.robot,
            link_masses=self.masses,
            link_lengths=self.lengths,
            rotor_inertia=[self.robot.motor.reflected_inertia] * 5,
        )
        self.urdf = urdf  # the camera's robot-only mirror loads the same file
        fd, path = tempfile.mkstemp(suffix=".urdf", prefix="wbrd_twin_")
        try:
            with os.fdopen(fd, "w") as fh:
                fh.write(urdf)
            self.body = pb.loadURDF(
                path,
                [0, 0, base_height(self.robot)],
                useFixedBase=False,
                flags=pb.URDF_USE_INERTIA_FROM_FILE,
                physicsClientId=c,
            )
        finally:
            os.unlink(path)
        self.joints = list(range(5))  # pybullet joint index = body joint - 1
        self._links = list(range(5))  # link_2..link_6 (pybullet link index = joint index)
        self._base_inv: Optional[Tuple[Any, Any]] = None  # base's inverse inertial frame (link_frames)
        self.end_links = (-1, 4)  # link_1 = base, link_6 = child of joint_5
        for li in range(-1, 5):
            pb.changeDynamics(
                self.body,
                li,
                lateralFriction=mu,
                linearDamping=0.0,
                angularDamping=0.0,
                jointDamping=0.0,
                physicsClientId=c,
            )
        self._cup_offset = -(self.robot.link_height / 2 + self.robot.cup_height)  # COM frame z
        self.weight = float(self.masses.sum()) * self.cfg.plant.gravity

    def close(self) -> None:
        if self.cid is not None and pb.isConnected(self.cid):
            pb.disconnect(self.cid)
        self.cid = None

    def __del__(self):  # pragma: no cover - best effort
        try:
            self.close()
        except Exception:
            pass

    # ------------------------------------------------------------------ reset
    def reset(self, seed: Optional[int] = None) -> None:
        """Flat on the floor, rear tip at x = 0, both pumps holding, t = 0."""
        if seed is not None:
            self.seed = int(seed)
        c, b = self.cid, self.body
        self.rng = np.random.default_rng(self.seed)
        self.motors = MotorBank(self.robot.motor, self.motor_errors)
        self.t = 0.0
        self.step_count = 0
        self._queue: deque = deque()
        self.duty = np.zeros(5)
        self.volts = [0.0] * 5
        self.torque = [0.0] * 5
        self.pulses: List[Tuple[float, float, int, float]] = []  # (start, end, joint idx, tau)
        if self.pulse_time >= 0:
            self.pulses.append(
                (
                    self.pulse_time,
                    self.pulse_time + self.pulse_duration,
                    self.pulse_joint - 1,
                    self.pulse_value,
                )
            )
        for j, tau, start, dur, clock in self.scheduled:
            if clock == "absolute":
                self.pulses.append((start, start + dur, j - 1, tau))
        self.phase_starts: List[float] = []
        self._next_random_pulse = self._draw_pulse_gap()
        self.seal_losses = 0
        if not hasattr(self, "_pump_cid"):
            self._pump_cid: List[Optional[int]] = [None, None]
        for k in (REAR, FRONT):
            if self._pump_cid[k] is not None:
                self._unseal(k)
        self.pump_cmd = [1, 1]
        self.vacuum = [0.0, 0.0]  # kPa below ambient, per cup
        self._sealed_flag = [False, False]  # the vacuum sensor's view (hysteresis)
        pb.resetBasePositionAndOrientation(
            b, [self.lengths[0] / 2, 0, base_height(self.robot)], [0, 0, 0, 1], physicsClientId=c
        )
        pb.resetBaseVelocity(b, [0, 0, 0], [0, 0, 0], physicsClientId=c)
        for j in self.joints:
            pb.resetJointState(b, j, 0.0, 0.0, physicsClientId=c)
        # Settle with the joints locked, then seal both pumps at the settled pose.
        pb.setJointMotorControlArray(
            b,
            self.joints,
            pb.VELOCITY_CONTROL,
            targetVelocities=[0.0] * 5,
            forces=[50.0] * 5,
            physicsClientId=c,
        )
        for _ in range(self.cfg.plant.settle_steps):
            pb.stepSimulation(physicsClientId=c)
        for k in (REAR, FRONT):  # both cups start sealed (vacuum at its level)
            if self._pump_cid[k] is None:
                self._seal(k)
            self.vacuum[k] = self.vacuum_level
            self._sealed_flag[k] = True
        self._set_friction_motors()
        self.jammed = False
        self.x0 = self._mid_x()

    def _set_friction_motors(self) -> None:
        f = self.motors.coulomb if self.motor_errors.coulomb_model == "constraint" else 0.0
        pb.setJointMotorControlArray(
            self.body,
            self.joints,
            pb.VELOCITY_CONTROL,
            targetVelocities=[0.0] * 5,
            forces=[f] * 5,
            physicsClientId=self.cid,
        )

    def _jam(self) -> None:
        """``errors.jam_joint`` jams: a zero-velocity motor far stronger than any motor torque
        holds it (a seized gearbox), from this physics step until the next reset."""
        self.jammed = True
        pb.setJointMotorControl2(
            self.body,
            self.joints[self.jam_joint],
            pb.VELOCITY_CONTROL,
            targetVelocity=0.0,
            force=1000.0,  # N m: ~100x the motors' stall torque
            physicsClientId=self.cid,
        )

    def _draw_pulse_gap(self) -> float:
        if self.pulse_rate <= 0:
            return math.inf
        return self.t + float(self.rng.exponential(1.0 / self.pulse_rate))

    # ------------------------------------------------------------------ inputs
    def command(self, duty: Sequence[float], at: Optional[float] = None) -> None:
        """Signed duty per joint (body numbering), applied from sim time ``at`` (default now).

        Non-finite or wrongly sized input is a ValueError; the duty in force is unchanged.
        """
        d = np.asarray(duty, dtype=float)
        if d.shape != (5,) or not np.all(np.isfinite(d)):
            raise ValueError(f"duty must be 5 finite numbers, got {duty!r}")
        d = np.clip(d, -self.robot.motor.duty_max, self.robot.motor.duty_max)
        at = self.t if at is None else float(at)
        if at <= self.t + 1e-12 and not self._queue:
            self._apply(d)
        else:
            self._queue.append((at, d))

    def _apply(self, d: np.ndarray) -> None:
        self.duty = d
        self.volts = self.motors.voltage(d)

    def set_pumps(self, pumps: Sequence[int]) -> None:
        """[rear, front], 1 = hold (seals once the cup presses the floor), 0 = release now."""
        if len(pumps) != 2:
            raise ValueError(f"pumps must be [rear, front], got {pumps!r}")
        new = [1 if int(x) else 0 for x in pumps]
        if sum(new) == 1 and sum(self.pump_cmd) == 2:  # a cup released: a phase starts now
            self._phase_start()
        self.pump_cmd = new
        for k in (REAR, FRONT):  # releasing opens the cup at once
            if not self.pump_cmd[k] and self._pump_cid[k] is not None:
                self._unseal(k)

    def _phase_start(self) -> None:
        """Phase-relative scheduled pulses (``errors.pulses`` with clock ``phase``) fire
        their START after this."""
        self.phase_starts.append(self.t)
        for j, tau, start, dur, clock in self.scheduled:
            if clock == "phase":
                self.pulses.append((self.t + start, self.t + start + dur, j - 1, tau))

    # ------------------------------------------------------------------ stepping
    def step(self, n: int = 1) -> None:
        """``n`` physics steps of the motor model + pybullet."""
        c, b, joints = self.cid, self.body, self.joints
        dt = self.dt
        check_seal = self.pull_off_limit > 0 or self.peel_limit > 0
        for _ in range(n):
            while self._queue and self._queue[0][0] <= self.t + 1e-9:
                self._apply(self._queue.popleft()[1])
            states = pb.getJointStates(b, joints, physicsClientId=c)
            omega = [s[1] for s in states]
            tau = self.motors.torque(self.volts, omega, dt)
            self.torque = tau
            applied = tau
            if self.pulses or self._next_random_pulse <= self.t:
                applied = list(tau)
                self._add_pulses(applied)
            pb.setJointMotorControlArray(b, joints, pb.TORQUE_CONTROL, forces=applied, physicsClientId=c)
            pb.stepSimulation(physicsClientId=c)
            self.step_count += 1
            self.t = self.step_count * dt
            if self.jam_joint >= 0 and not self.jammed and self.t >= self.jam_time:
                self._jam()
            if check_seal:
                self._check_seals()
            self._update_vacuum()

    def advance_tick(
        self,
        duty: Optional[Sequence[float]] = None,
        pumps: Optional[Sequence[int]] = None,
        latency: float = 0.0,
    ) -> None:
        """One control period: optional new duty/pumps (after ``latency``), then the steps."""
        if pumps is not None:
            self.set_pumps(pumps)
        if duty is not None:
            self.command(duty, at=self.t + latency)
        self.step(self.steps_per_tick)

    def _add_pulses(self, applied: list) -> None:
        t = self.t
        while self._next_random_pulse <= t:
            j = int(self.rng.integers(5))
            s = 1.0 if self.rng.random() < 0.5 else -1.0
            self.pulses.append(
                (
                    self._next_random_pulse,
                    self._next_random_pulse + self.pulse_duration,
                    j,
                    s * self.pulse_torque,
                )
            )
            self._next_random_pulse = self._draw_pulse_gap()
        keep = []
        for p in self.pulses:
            if p[0] <= t < p[1]:
                applied[p[2]] += p[3]
            if t < p[1]:
                keep.append(p)
        self.pulses = keep

    # ------------------------------------------------------------------ pumps / contact
    def _link_com_pose(self, li: int):
        if li == -1:
            return pb.getBasePositionAndOrientation(self.body, physicsClientId=self.cid)
        s = pb.getLinkState(self.body, li, computeForwardKinematics=1, physicsClientId=self.cid)
        return s[0], s[1]

    def floor_force(self, k: int) -> float:
        """Sum of the floor's normal contact forces on end ``k`` (0 rear, 1 front), N."""
        pts = pb.getContactPoints(
            bodyA=self.body, bodyB=self.floor, linkIndexA=self.end_links[k], physicsClientId=self.cid
        )
        return float(sum(p[9] for p in pts))

    def _pump_reaction(self, k: int) -> np.ndarray:
        """Force (3) and moment (3) the pump constraint applies to the cup (world frame)."""
        cid = self._pump_cid[k]
        if cid is None:
            return np.zeros(6)
        # getConstraintState reports the force the constraint applies to the parent (cup)
        # (checked: +weight share in z at rest).
        return np.asarray(pb.getConstraintState(cid, physicsClientId=self.cid), float)

    def resting(self, k: int) -> bool:
        """Cup ``k`` rests on the floor: normal force over the threshold and its face flat
        (end link tilt <= ``seal_tilt_deg``)."""
        if self.floor_force(k) <= self.contact_threshold:
            return False
        _, orn = self._link_com_pose(self.end_links[k])
        z = pb.getMatrixFromQuaternion(orn)[8]  # link z axis . world z = cos(tilt)
        return z >= math.cos(self.seal_tilt)

    def _update_vacuum(self) -> None:
        """One physics step of the cups' vacuum (module docstring); seals a cup whose
        vacuum reaches ``seal_on_kpa``."""
        for k in (REAR, FRONT):
            held = self._pump_cid[k] is not None
            v = self.vacuum[k]
            if self.pump_cmd[k] and (held or self.resting(k)):
                v = self.vacuum_level + (v - self.vacuum_level) * self._leak
            else:
                v *= self._leak
            self.vacuum[k] = v
            if self.pump_cmd[k] and not held and v >= self.seal_on:
                self._seal(k)
            if v >= self.seal_on:
                self._sealed_flag[k] = True
            elif v <= self.seal_off:
                self._sealed_flag[k] = False

    def sealed(self) -> Tuple[bool, bool]:
        """Per cup (rear, front): vacuum over the seal threshold, with hysteresis (what the
        board's vacuum sensing reports)."""
        return (self._sealed_flag[0], self._sealed_flag[1])

    def _unseal(self, k: int) -> None:
        pb.removeConstraint(self._pump_cid[k], physicsClientId=self.cid)
        self._pump_cid[k] = None
        pb.setCollisionFilterPair(self.body, self.floor, self.end_links[k], -1, 1, physicsClientId=self.cid)

    def _seal(self, k: int) -> None:
        li = self.end_links[k]
        pos, orn = self._link_com_pose(li)
        cup = [0.0, 0.0, self._cup_offset]
        world_cup, _ = pb.multiplyTransforms(pos, orn, cup, [0, 0, 0, 1])
        cid = pb.createConstraint(
            self.body,
            li,
            -1,
            -1,
            pb.JOINT_FIXED,
            [0, 0, 0],
            parentFramePosition=cup,
            childFramePosition=world_cup,
            parentFrameOrientation=[0, 0, 0, 1],
            childFrameOrientation=orn,
            physicsClientId=self.cid,
        )
        pb.changeConstraint(cid, maxForce=self.pump_max_force, physicsClientId=self.cid)
        self._pump_cid[k] = cid
        # The sealed cup is carried by the constraint alone (a contact fighting a fixed
        # constraint at a slightly penetrated pose would saturate it): no floor collision.
        pb.setCollisionFilterPair(self.body, self.floor, li, -1, 0, physicsClientId=self.cid)

    def _check_seals(self) -> None:
        for k in (REAR, FRONT):
            if self._pump_cid[k] is None:
                continue
            r = self._pump_reaction(k)
            pull = -r[2]  # constraint pulling the cup down = the floor being pulled up
            if (self.pull_off_limit > 0 and pull > self.pull_off_limit) or (
                self.peel_limit > 0 and abs(r[4]) > self.peel_limit
            ):
                self._unseal(k)
                self.vacuum[k] = 0.0  # the cup opens: ambient air rushes in
                self.seal_losses += 1

    def holding(self) -> Tuple[bool, bool]:
        return (self._pump_cid[0] is not None, self._pump_cid[1] is not None)

    def contact(self) -> List[float]:
        """Contract ``contact`` layout: [rear_on_floor, front_on_floor, rear_N, front_N]."""
        out_on, out_f = [], []
        for k in (REAR, FRONT):
            floor = self.floor_force(k)
            f = floor + float(self._pump_reaction(k)[2])
            on = self._pump_cid[k] is not None or floor > self.contact_threshold
            out_on.append(1.0 if on else 0.0)
            out_f.append(f)
        return out_on + out_f

    # ------------------------------------------------------------------ state
    def joint_state(self) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Ground truth (q rad, qdot rad/s, motor output torque N m), body numbering."""
        s = pb.getJointStates(self.body, self.joints, physicsClientId=self.cid)
        return (np.array([x[0] for x in s]), np.array([x[1] for x in s]), np.array(self.torque, float))

    def link_frames(self) -> List[Tuple[np.ndarray, np.ndarray]]:
        """World (origin, rotation matrix) of link_1..link_6's URDF frames (rear marker)."""
        out = []
        c, b = self.cid, self.body
        pos, orn = pb.getBasePositionAndOrientation(b, physicsClientId=c)
        # base: the URDF frame is the COM frame shifted back by the inertial origin (fixed).
        inv = self._base_inv
        if inv is None:
            dyn = pb.getDynamicsInfo(b, -1, physicsClientId=c)
            inv = self._base_inv = pb.invertTransform(dyn[3], dyn[4])
        inv_p, inv_o = inv
        p0, o0 = pb.multiplyTransforms(pos, orn, inv_p, inv_o)
        out.append((np.array(p0), np.array(pb.getMatrixFromQuaternion(o0)).reshape(3, 3)))
        # one forward-kinematics pass for the five links (same values as one call per link)
        for s in pb.getLinkStates(b, self._links, computeForwardKinematics=1, physicsClientId=c):
            out.append((np.array(s[4]), np.array(pb.getMatrixFromQuaternion(s[5])).reshape(3, 3)))
        return out

    def link_coms(self) -> np.ndarray:
        """(6, 3) world centres of mass, link_1..link_6."""
        out = [pb.getBasePositionAndOrientation(self.body, physicsClientId=self.cid)[0]]
        for li in range(5):
            out.append(
                pb.getLinkState(self.body, li, computeForwardKinematics=1, physicsClientId=self.cid)[0]
            )
        return np.asarray(out, float)

    def marker_points(self) -> np.ndarray:
        """(7, 3) world centres of the marker discs' visible faces: rear tip, joint 1..5, front tip."""
        frames = self.link_frames()
        y = -(self.robot.link_width / 2.0 + 0.0021)
        pts = [frames[0][0] + frames[0][1] @ np.array([0.0, y, 0.0])]
        for k, (o, R) in enumerate(frames):
            pts.append(o + R @ np.array([self.lengths[k], y, 0.0]))
        return np.asarray(pts)

    def _mid_x(self) -> float:
        pts = self.marker_points()
        return float((pts[0, 0] + pts[-1, 0]) / 2.0)

    def advance(self) -> float:
        """Distance advanced toward +x since reset (mid-point of the two tips), m."""
        return self._mid_x() - self.x0

    def set_pose(
        self, q: Sequence[float], base_xyz: Sequence[float] = (0.0, 0.0, None), pitch: float = 0.0
    ) -> None:
        """Put the chain at joint angles ``q`` (kinematic, no stepping) for rendering.

        link_1 rests on the floor with its rear tip at ``base_xyz`` (z default: cups on the
        floor) and pitch ``pitch`` (rad, about +y).
        """
        qa = np.asarray(q, float)
        if qa.shape != (5,):
            raise ValueError("q must have 5 joint angles")
        z = base_height(self.robot) if base_xyz[2] is None else base_xyz[2]
        orn = pb.getQuaternionFromEuler([0, pitch, 0])
        com, _ = pb.multiplyTransforms(
            [base_xyz[0], base_xyz[1], z], orn, [self.lengths[0] / 2, 0, 0], [0, 0, 0, 1]
        )
        pb.resetBasePositionAndOrientation(self.body, com, orn, physicsClientId=self.cid)
        for j in self.joints:
            pb.resetJointState(self.body, j, float(qa[j]), 0.0, physicsClientId=self.cid)
