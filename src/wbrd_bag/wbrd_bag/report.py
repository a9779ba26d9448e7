"""wbrd_report: the paper's figures for one recorded run or several (bag folders), pure
(the bags are decoded with their own ros2msg schemas by mcap-ros2-support; no rclpy).

Per run, from the contract topics in body numbering:

* tracking error e = measured (``sim/joint_states`` if present, else ``joint_states``) minus
  ``reference`` at the same stamp;
* ||Delta|| = ||e|| (Euclidean over the 5 joints, the quantity of the switching guard
  ||Delta|| <= SW*);
* energy = integral of u^2 dt over the applied duties of ``actuation`` (zero-order hold over
  the control period: the sum of u_k^2 (t_{k+1} - t_k), duty counts^2 s). The paper's Fig. 8/12b
  plot "the integral of u^2"; it does not say whether per joint or summed: summed over the 5
  joints here, per joint in the JSON;
* advance = last ``sim/advance``, cycles = completed b->a phase pairs, cm/cycle;
  phases = entries into modes a and b; failures = entries into safe_stop.

One scoring for twin and hardware runs (issue 24): every run is scored on the camera's error
(``joint_states`` - ``reference``: what the controller saw; ``camera_rms_error_rad``) and,
where the twin's ground truth exists, on the true error too (``true_rms_error_rad``).
``rms_error_rad`` / ``measured_from`` are the truth where it exists, else the camera's. The
distance: ``sim/advance`` (truth) and the camera's ``camera/advance`` (with a homography), each
with its cm/cycle (``true_cm_per_cycle``, ``camera_cm_per_cycle``); ``advance_m`` /
``cm_per_cycle`` / ``advance_from`` are the truth where it exists, else the camera's, so a
hardware run has a cm/cycle. A comparison of several bags says what it compares
(``compared_on``): the true error when every run has it, else the camera's for all.

Figures (PNG, one per figure, all runs together; the labels come from the bag's
``custom_data``: controller, scenario, re-drive):

* ``fig7_joints.png``   (paper Fig. 7 / 11): each joint against its reference;
* ``fig9_delta.png``    (Fig. 9 / 12a): ||Delta|| over time, log scale;
* ``fig8_energy.png``   (Fig. 8 / 12b): integral of u^2 over time;
* ``summary.png``       the summary table;
* ``report.html``       one self-contained page (figures embedded, table), and ``report.json``.

With one bag and no ``--out`` the files go into the bag folder, and ``run.png`` (the
three panels of that run) is written too. The command is :mod:`wbrd_bag.report_cli`.
"""

from __future__ import annotations

import base64
import html
import json
from pathlib import Path
from typing import Dict, List, Sequence

import numpy as np

from .bag_reader import custom_data, mcap_files


def _stamp(msg) -> float:
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


def load_run(bag: Path, ns: str = "/wbrd") -> Dict[str, object]:
    """The series a report needs, decoded from the bag's own ros2msg schemas (pure Python:
    mcap-ros2-support; no rclpy, so reports run wherever the bag is)."""
    from mcap_ros2.reader import read_ros2_messages

    series: Dict[str, List] = {"reference": [], "joint_states": [], "sim/joint_states": [], "actuation": []}
    modes, advance, cam_advance = [], [], []
    wanted = [f"{ns}/{t}" for t in (*series, "mode", "sim/advance", "camera/advance")]
    for path in mcap_files(bag):
        for m in read_ros2_messages(str(path), topics=wanted):
            name = m.channel.topic[len(ns) + 1 :]
            msg = m.ros_msg
            if name == "actuation":
                series[name].append((_stamp(msg), np.array(msg.duty if msg.enable else [0] * 5, float)))
            elif name in series:
                series[name].append((_stamp(msg), np.array(msg.position, float)))
            elif name == "mode":
                modes.append((m.log_time_ns * 1e-9, msg.data))
            elif name == "sim/advance":
                advance.append((m.log_time_ns * 1e-9, msg.data))
            elif name == "camera/advance" and np.isfinite(msg.data):
                cam_advance.append((m.log_time_ns * 1e-9, msg.data))
    for v in series.values():
        v.sort(key=lambda x: x[0])
    modes.sort()
    advance.sort()
    cam_advance.sort()
    return {"series": series, "modes": modes, "advance": advance, "camera_advance": cam_advance}


def _meas_key(s) -> str:
    return "sim/joint_states" if s["sim/joint_states"] else "joint_states"


def tracking(run: Dict[str, object], key: str = ""):
    """(stamps, errors N x 5) where a measurement (``key``: sim/joint_states or joint_states;
    default: the truth if recorded) and a reference share a stamp."""
    s = run["series"]
    meas = {round(t, 6): q for t, q in s[key or _meas_key(s)] if q.size == 5}
    ts, errs = [], []
    for t, ref in s["reference"]:
        q = meas.get(round(t, 6))
        if q is not None and ref.size == 5 and np.all(np.isfinite(q)):
            ts.append(t)
            errs.append(q - ref)
    return np.array(ts), (np.array(errs) if errs else np.zeros((0, 5)))


def energy(run: Dict[str, object]):
    """(stamps, cumulative integral of u^2 dt per joint, N x 5): zero-order hold."""
    a = run["series"]["actuation"]
    if not a:
        return np.zeros(0), np.zeros((0, 5))
    t = np.array([x for x, _ in a])
    u = np.array([v for _, v in a])
    dt = np.diff(t, append=t[-1] + (np.median(np.diff(t)) if len(t) > 1 else 0.0))
    return t, np.cumsum(u**2 * dt[:, None], axis=0)


def _scores(e) -> tuple:
    """(RMS over ticks of ||e||, max |e|), None for no ticks."""
    if not len(e):
        return None, None
    return float(np.sqrt(np.mean(np.sum(e**2, axis=1)))), float(np.max(np.abs(e)))


def _per_cycle(adv, cycles):
    return (100.0 * adv / cycles) if adv is not None and cycles else None


def summarise(run: Dict[str, object]) -> Dict[str, object]:
    s = run["series"]
    _, e = tracking(run)
    cam_rms, cam_max = _scores(tracking(run, "joint_states")[1])
    true_rms, true_max = (
        _scores(tracking(run, "sim/joint_states")[1]) if s["sim/joint_states"] else (None, None)
    )
    _, E = energy(run)
    duty = np.array([u for _, u in s["actuation"] if u.size == 5]) if s["actuation"] else np.zeros((0, 5))
    modes = [m for _, m in run["modes"]]  # type: ignore[attr-defined]  # (run: a JSON-like record)
    entries = [m for i, m in enumerate(modes) if i == 0 or modes[i - 1] != m]
    phases = sum(1 for m in entries if m in ("a", "b"))
    # one cycle = a mode-b phase then a mode-a phase (the gait starts flat, with mode b)
    cycles = sum(1 for i in range(1, len(entries)) if entries[i] == "a" and "b" in entries[:i])
    true_adv = float(run["advance"][-1][1]) if run["advance"] else None
    cam = run.get("camera_advance") or []
    cam_adv = float(cam[-1][1]) if cam else None
    adv = true_adv if true_adv is not None else cam_adv
    return {
        "ticks": len(s["actuation"]),
        "measured_from": _meas_key(s),
        "rms_error_rad": float(np.sqrt(np.mean(np.sum(e**2, axis=1)))) if len(e) else None,
        "max_error_rad": float(np.max(np.abs(e))) if len(e) else None,
        "energy_duty2": float(np.sum(duty**2)) if len(duty) else 0.0,
        "energy_u2_s": float(E[-1].sum()) if len(E) else 0.0,
        "energy_u2_s_per_joint": [float(x) for x in E[-1]] if len(E) else [0.0] * 5,
        "camera_rms_error_rad": cam_rms,
        "camera_max_error_rad": cam_max,
        "true_rms_error_rad": true_rms,
        "true_max_error_rad": true_max,
        "advance_m": adv,
        "advance_from": "sim/advance"
        if true_adv is not None
        else ("camera/advance" if cam_adv is not None else None),
        "camera_advance_m": cam_adv,
        "true_advance_m": true_adv,
        "cycles": cycles,
        "cm_per_cycle": _per_cycle(adv, cycles),
        "camera_cm_per_cycle": _per_cycle(cam_adv, cycles),
        "true_cm_per_cycle": _per_cycle(true_adv, cycles),
        "phases": phases,
        "failures": sum(1 for m in entries if m == "safe_stop"),
        "modes": modes,
    }


def label(bag: Path) -> str:
    """'controller / scenario' from the bag's custom_data (re-drives say so), else the folder."""
    c = custom_data(bag)
    parts = [c.get("controller") or "?", c.get("scenario") or "default"]
    if c.get("redrive_of"):
        parts.append("re-drive")
    return f"{Path(bag).name}: " + " / ".join(parts)


# ------------------------------------------------------------------ figures
def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def fig_joints(runs, labels, path: Path) -> None:
    """Fig. 7 / 11: each joint against its reference (one column per run)."""
    plt = _plt()
    n = len(runs)
    fig, ax = plt.subplots(5, n, figsize=(4.5 * n, 10), sharex="col", squeeze=False)
    for c, (run, lab) in enumerate(zip(runs, labels)):
        s = run["series"]
        ref = s["reference"]
        meas = s[_meas_key(s)]
        for j in range(5):
            a = ax[j][c]
            if meas:
                a.plot([t for t, _ in meas], [np.rad2deg(q[j]) for _, q in meas], lw=1.2, label="measured")
            if ref:
                a.plot([t for t, _ in ref], [np.rad2deg(q[j]) for _, q in ref], "--", lw=1, label="reference")
            a.set_ylabel(f"joint_{j + 1} [deg]", fontsize=8)
        ax[0][c].set_title(lab, fontsize=9)
        ax[0][c].legend(fontsize=7, loc="upper right")
        ax[4][c].set_xlabel("stamp [s]")
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def _fig_over_time(runs, labels, path: Path, curve, ylabel: str, log: bool) -> None:
    """One curve per run against the time since its first tick; ``curve(run) -> (t, y)``."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(9, 4))
    for run, lab in zip(runs, labels):
        t, y = curve(run)
        if len(t):
            (ax.semilogy if log else ax.plot)(t - t[0], y, lw=1.2, label=lab)
    ax.set_xlabel("time since the first tick [s]")
    ax.set_ylabel(ylabel)
    ax.legend(fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def fig_delta(runs, labels, path: Path) -> None:
    """Fig. 9 / 12a: ||Delta|| on a log scale."""

    def curve(run):
        t, e = tracking(run)
        return t, np.maximum(np.rad2deg(np.linalg.norm(e, axis=1)), 1e-3) if len(t) else e

    _fig_over_time(runs, labels, path, curve, "||Delta|| [deg] (log)", log=True)


def fig_energy(runs, labels, path: Path) -> None:
    """Fig. 8 / 12b: integral of u^2 over time (summed over the joints)."""

    def curve(run):
        t, E = energy(run)
        return t, E.sum(axis=1)

    _fig_over_time(runs, labels, path, curve, "integral of u^2 dt [duty^2 s]", log=False)


TABLE = (
    ("RMS ||e|| camera [deg]", "camera_rms_error_rad", lambda v: f"{np.rad2deg(v):.2f}"),
    ("RMS ||e|| true [deg]", "true_rms_error_rad", lambda v: f"{np.rad2deg(v):.2f}"),
    ("max |e| [deg]", "max_error_rad", lambda v: f"{np.rad2deg(v):.2f}"),
    ("energy [duty^2 s]", "energy_u2_s", lambda v: f"{v:.0f}"),
    ("advance [m]", "advance_m", lambda v: f"{v:.3f}"),
    ("cm/cycle true", "true_cm_per_cycle", lambda v: f"{v:.1f}"),
    ("cm/cycle camera", "camera_cm_per_cycle", lambda v: f"{v:.1f}"),
    ("phases", "phases", str),
    ("failures", "failures", str),
)


def table_rows(summaries, labels):
    return [
        [lab] + [("-" if s.get(k) is None else f(s[k])) for _, k, f in TABLE]
        for s, lab in zip(summaries, labels)
    ]


def fig_table(summaries, labels, path: Path) -> None:
    plt = _plt()
    fig, ax = plt.subplots(figsize=(13, 0.6 + 0.45 * len(labels)))
    ax.axis("off")
    t = ax.table(
        cellText=table_rows(summaries, labels), colLabels=["run"] + [h for h, _, _ in TABLE], loc="center"
    )
    t.auto_set_font_size(False)
    t.set_fontsize(8)
    t.auto_set_column_width(list(range(len(TABLE) + 1)))
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def plot(run: Dict[str, object], path: Path) -> None:
    """``run.png``: angles vs references, ||Delta||, duty of one run."""
    plt = _plt()
    s = run["series"]
    key = _meas_key(s)
    fig, ax = plt.subplots(3, 1, figsize=(10, 9), sharex=True)
    for j in range(5):
        if s["reference"]:
            ax[0].plot(
                [t for t, _ in s["reference"]],
                [np.rad2deg(q[j]) for _, q in s["reference"]],
                "--",
                color=f"C{j}",
                lw=1,
            )
        if s[key]:
            ax[0].plot(
                [t for t, _ in s[key]],
                [np.rad2deg(q[j]) for _, q in s[key]],
                color=f"C{j}",
                lw=1.2,
                label=f"joint_{j + 1}",
            )
        if s["actuation"]:
            ax[2].plot([t for t, _ in s["actuation"]], [u[j] for _, u in s["actuation"]], color=f"C{j}", lw=1)
    t, e = tracking(run)
    if len(t):
        ax[1].semilogy(t, np.maximum(np.rad2deg(np.linalg.norm(e, axis=1)), 1e-3))
    ax[0].set_ylabel("angle [deg] (dashed: reference)")
    ax[0].legend(loc="upper right", fontsize=8)
    ax[1].set_ylabel("||Delta|| [deg]")
    ax[2].set_ylabel("duty [-255, 255]")
    ax[2].set_xlabel("stamp [s]")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)
    plt.close(fig)


def write_html(path: Path, figures: Sequence[Path], summaries, labels) -> None:
    """One self-contained page: the figures embedded as data URIs, the table as HTML."""
    head = "".join(f"<th>{html.escape(h)}</th>" for h in ["run"] + [h for h, _, _ in TABLE])
    rows = "".join(
        "<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in r) + "</tr>"
        for r in table_rows(summaries, labels)
    )
    imgs = "".join(
        f"<h2>{html.escape(f.stem)}</h2><img alt='{html.escape(f.stem)}' src='data:image/png;base64,"
        f"{base64.b64encode(f.read_bytes()).decode()}'/>"
        for f in figures
    )
    path.write_text(
        f"<!doctype html><html><head><meta charset='utf-8'><title>WBRD run comparison</title>"
        f"<style>body{{font-family:sans-serif}} td,th{{border:1px solid #999;padding:3px 8px}}"
        f" table{{border-collapse:collapse}} img{{max-width:100%}}</style></head><body>"
        f"<h1>WBRD run comparison</h1><p>Compared on the {html.escape(compared_on(summaries))}.</p>"
        f"<table><tr>{head}</tr>{rows}</table>{imgs}</body></html>"
    )


def compared_on(summaries) -> str:
    """What a comparison of these runs compares: the true error when every run has ground
    truth, else the camera's (what each controller saw) for all."""
    if summaries and all(s.get("true_rms_error_rad") is not None for s in summaries):
        return "true error (sim/joint_states - reference); camera error alongside"
    return "camera error (joint_states - reference: what the controller saw)"


def report(bags: Sequence[Path], out: Path) -> Dict[str, object]:
    """Every figure, the HTML page and the JSON of ``bags`` into ``out``; returns the JSON."""
    out.mkdir(parents=True, exist_ok=True)
    runs = [load_run(b) for b in bags]
    labels = [label(b) for b in bags]
    summaries = [summarise(r) for r in runs]
    figs = [out / "fig7_joints.png", out / "fig9_delta.png", out / "fig8_energy.png", out / "summary.png"]
    fig_joints(runs, labels, figs[0])
    fig_delta(runs, labels, figs[1])
    fig_energy(runs, labels, figs[2])
    fig_table(summaries, labels, figs[3])
    write_html(out / "report.html", figs, summaries, labels)
    result: Dict[str, object] = {
        "compared_on": compared_on(summaries),
        "runs": [
            dict(s, bag=str(b), label=lab, custom_data=custom_data(b))
            for s, b, lab in zip(summaries, bags, labels)
        ],
        "figures": [str(f) for f in figs],
        "html": str(out / "report.html"),
    }
    (out / "report.json").write_text(json.dumps(result, indent=1))
    return result
