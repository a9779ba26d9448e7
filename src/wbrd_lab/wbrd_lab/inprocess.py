"""The in-process runner: controller core + twin plant + camera renderer + vision pipeline in
ONE process, lock-stepped exactly as the node graph runs them, without DDS. For Monte Carlo,
tuning and quick experiments; the graph stays the reference (tests/lab/test_inprocess_agreement.py
checks that both feed the loop the same inputs).

Per tick k (t_k = k * period), as ``wbrd_sim.sim_node`` + ``wbrd_camera`` + ``wbrd_controller``:

1. the twin measures (``wbrd_sim.measure``: the frame through ``MarkerPipeline.process``
   in image mode, noisy ground truth otherwise), stamped t_k (the stamp's 1 ns rounding is
   reproduced: the controller sees ``sec + nanosec * 1e-9``); the pipeline's hint is the
   camera node's: the reference of tick k-1 moved on by its rate, x* + x_b* (t_k - t_{k-1});
2. the controller node's loop, the same object (``wbrd_control.loop.ControllerLoop.tick``:
   auto start, anchor check, step, fault on exception, duty in counts, exit decision) fed what
   the node is fed: the measurement, its stamp time and the board's sealed flags of the
   previous tick (``board/state`` is published after the actuation is applied, before the
   plant steps, so measurement k sees the flags of tick k-1; none before the first);
3. the actuation is applied: pumps at t_k, duties ``latency`` later, the sealed flags read,
   the plant advances one period.

Never a missed tick (the graph's ``command_timeout`` cannot occur in-process). The
controller's steady clock (stale-measurement watchdog) is the sim time here, so a run is
deterministic for a seed; in the graph it is the wall clock.

The run ends as the controller node's ``exit_when_done``: gait done (IDLE after its cycles)
or a safe stop; ``max_ticks`` (default: enough for every phase to use its Ts) is a time-out.

CLI (``wbrd_lab.inprocess_cli``): ``wbrd_inprocess --controller hadrc --cycles 1 [--scenario NAME]
[--seed N] [--plot out.png]`` prints progress on stderr and the run's summary as one JSON line.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence

import numpy as np

from wbrd_common import config as cfg
from wbrd_common import contract
from wbrd_control.controller import WbrdController
from wbrd_control.loop import ControllerLoop
from wbrd_control.params import load, override
from wbrd_sim.measure import camera_noise_rad, joint_noise_rad, render_frame
from wbrd_sim.params import load_sim_params, merge
from wbrd_sim.plant import Plant
from wbrd_sim.renderer import Renderer
from wbrd_vision.hint import ReferenceHint
from wbrd_vision.params import NODE_NAME as VISION_NODE
from wbrd_vision.params import VisionConfig, vision_config
from wbrd_vision.pipeline import MarkerPipeline

OUTCOMES = ("done", "safe_stop", "timeout")


@dataclass
class RunResult:
    """One run. Arrays per tick (N, 5), body numbering; ``rms`` / ``energy`` as in
    ``wbrd_bag.report.summarise`` (ground truth vs reference; sum of applied duty^2) and
    ``energy_integral`` = sum(u^2) * period (the paper's Fig. 12b integral, counts^2 s)."""

    controller: str
    seed: int
    outcome: str  # done | safe_stop | timeout
    reason: str
    t: np.ndarray
    q: np.ndarray  # ground truth at t_k
    y: np.ndarray  # measurement (NaN = invalid)
    ref: np.ndarray
    duty: np.ndarray  # applied, counts
    modes: List[str]
    rms: float
    max_error: float
    energy: float
    energy_integral: float
    advance: float
    wall_s: float
    violations: int = 0  # ticks with a true angle beyond a Table 1 limit
    contact: Optional[np.ndarray] = None  # (N, 4) twin ground truth [rear_on, front_on, rear_N, front_N]
    sealed: Optional[np.ndarray] = None  # (N, 2) the sealed flags the loop was fed (NaN: no report yet)

    @property
    def failed(self) -> bool:
        return self.outcome != "done" or self.violations > 0

    def summary(self) -> Dict[str, Any]:
        return {
            "controller": self.controller,
            "seed": self.seed,
            "outcome": self.outcome,
            "reason": self.reason,
            "ticks": int(len(self.t)),
            "rms": self.rms,
            "max_error": self.max_error,
            "energy": self.energy,
            "energy_integral": self.energy_integral,
            "advance": self.advance,
            "violations": self.violations,
            "wall_s": self.wall_s,
        }


def controller_params(
    controller: str = "hadrc",
    cycles: int = 1,
    files: Sequence[str] = (),
    changes: Optional[Mapping[str, Any]] = None,
):
    """(ControllerParams, RobotConfig) of config/control.yaml + ``files`` with the run's
    choices (as the graph's ``-p controller:=... cycles:=... auto_start:=true``)."""
    p, robot = load(files)
    ch = {"controller": controller, "cycles": int(cycles), "auto_start": True, "exit_when_done": True}
    ch.update(changes or {})
    return override(p, ch), robot


def run(
    controller: str = "hadrc",
    cycles: int = 1,
    scenario: Optional[str] = None,
    sim_overrides: Optional[Mapping[str, Any]] = None,
    control_files: Sequence[str] = (),
    control_changes: Optional[Mapping[str, Any]] = None,
    seed: Optional[int] = None,
    measurement: Optional[str] = None,
    max_ticks: Optional[int] = None,
    sim_params: Optional[Mapping[str, Any]] = None,
    progress: Optional[Callable[[str], None]] = None,
    progress_every: int = 100,
    on_core: Optional[Callable[[Any], None]] = None,
) -> RunResult:
    """One lock-stepped run (module docstring). ``sim_params``: complete twin parameters
    (else config/sim.yaml + ``scenario`` + ``sim_overrides``); ``control_changes``: dotted
    ControllerParams keys (``{"hadrc.wo": [...]}``); ``on_core`` gets the WbrdController
    before the first tick (instrumentation for analysis)."""
    wall0 = time.perf_counter()
    params = dict(sim_params) if sim_params is not None else load_sim_params(scenario, sim_overrides)
    if measurement is not None:
        params = merge(params, {"measurement": measurement})
    if seed is not None:
        params = merge(params, {"seed": int(seed)})
    p, robot = controller_params(controller, cycles, control_files, control_changes)
    core = WbrdController(p, robot)
    if on_core is not None:
        on_core(core)
    plant = Plant.from_params(params)
    camera: Optional[Renderer] = None
    try:
        c = plant.cfg
        image = c.measurement == "image"
        camera = Renderer(plant.cfg.camera) if image else None
        vparams = cfg.load_node_params(VISION_NODE)
        pipe = MarkerPipeline(VisionConfig.from_params(vparams)) if image else None
        vnode = vision_config(vparams)
        hint = ReferenceHint(vnode.reference_max_age)  # the camera node's, fed the same way
        rng = np.random.default_rng(plant.seed + 1)  # the twin's measurement stream
        jnoise, cnoise = joint_noise_rad(c), camera_noise_rad(c)
        period, latency = plant.robot.control_period, c.latency
        if max_ticks is None:
            max_ticks = int(math.ceil((2 * cycles * (p.supervisor.ts + 2.0) + 5.0) / period))
        lo, hi = np.asarray(robot.lower), np.asarray(robot.upper)
        loop = ControllerLoop(core, auto_start=True, exit_when_done=True)  # as the graph's walk
        sealed = None
        T, Q, Y, R, U, M, C, S = [], [], [], [], [], [], [], []
        outcome, reason = "timeout", f"no end of the gait within {max_ticks} ticks"
        for k in range(max_ticks):
            t = k * period
            q, _, _ = plant.joint_state()
            tc = contract.stamp_time(t)  # t through the stamp, as the node reads it
            if image:
                y = np.asarray(
                    pipe.process(  # type: ignore[union-attr]  # (image mode: a pipeline)
                        render_frame(plant, camera, rng, cnoise), hint=hint.at(tc)
                    ).angles,
                    float,
                )
                if y.shape != (5,):
                    y = np.full(5, np.nan)
            else:
                y = q + (rng.normal(0.0, jnoise, 5) if jnoise > 0 else 0.0)
            tick = loop.tick(tc, y, sealed, steady=tc)  # (the twin's board raises no alarm)
            if tick.step is not None:
                refx = tick.step.reference[0]
                if vnode.reference_hint:
                    hint.update(tc, refx, tick.step.reference[1])
            else:
                refx = np.full(5, np.nan)
            duty = tick.duty
            T.append(t)
            Q.append(q)
            Y.append(y)
            R.append(np.asarray(refx, float))
            U.append(duty)
            M.append(tick.mode.value)
            C.append(plant.contact())
            S.append((math.nan, math.nan) if sealed is None else tuple(float(f) for f in sealed))
            plant.set_pumps(tick.pumps)
            plant.command(duty, at=t + latency)
            sealed = plant.sealed()
            plant.step(plant.steps_per_tick)
            if progress and k % progress_every == 0:
                progress(f"[inprocess] {controller} seed {plant.seed}: tick {k} t={t:.2f}s mode={M[-1]}")
            if loop.exit is not None:
                outcome, reason = loop.exit.outcome, loop.exit.reason
                break
        q_arr, r_arr, u_arr = np.array(Q), np.array(R), np.array(U)
        ok = np.all(np.isfinite(r_arr), axis=1) & np.all(np.isfinite(q_arr), axis=1)
        e = (q_arr - r_arr)[ok]
        energy = float(np.sum(u_arr**2))
        return RunResult(
            controller=controller,
            seed=plant.seed,
            outcome=outcome,
            reason=reason,
            t=np.array(T),
            q=q_arr,
            y=np.array(Y),
            ref=r_arr,
            duty=u_arr,
            modes=M,
            rms=float(np.sqrt(np.mean(np.sum(e**2, axis=1)))) if len(e) else float("nan"),
            max_error=float(np.max(np.abs(e))) if len(e) else float("nan"),
            energy=energy,
            energy_integral=energy * period,
            advance=float(plant.advance()),
            wall_s=time.perf_counter() - wall0,
            contact=np.array(C),
            sealed=np.array(S, float).reshape(-1, 2),
            violations=int(np.count_nonzero(np.any((q_arr < lo) | (q_arr > hi), axis=1))),
        )
    finally:
        if camera is not None:
            camera.close()
        plant.close()


def plot(result: RunResult, path) -> None:
    """PNG: angles vs reference, ||Delta||, duties (as wbrd_report's plot of a bag)."""
    import matplotlib  # (only for --plot: the runs themselves need no plotting library)

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(3, 1, figsize=(10, 9), sharex=True)
    for j in range(5):
        ax[0].plot(result.t, np.rad2deg(result.ref[:, j]), "--", color=f"C{j}", lw=1)
        ax[0].plot(result.t, np.rad2deg(result.q[:, j]), color=f"C{j}", lw=1.2, label=f"joint_{j + 1}")
        ax[2].plot(result.t, result.duty[:, j], color=f"C{j}", lw=1)
    err = np.rad2deg(np.linalg.norm(result.q - result.ref, axis=1))
    ax[1].semilogy(result.t, np.maximum(err, 1e-3))
    ax[0].set_ylabel("angle [deg] (dashed: reference)")
    ax[0].legend(loc="upper right", fontsize=8)
    ax[1].set_ylabel("||tracking error|| [deg]")
    ax[2].set_ylabel("duty [-255, 255]")
    ax[2].set_xlabel("t [s]")
    ax[0].set_title(
        f"{result.controller} (in-process, seed {result.seed}): {result.outcome}, "
        f"RMS {result.rms:.4f} rad, energy {result.energy:.3g}"
    )
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
