"""Figures of a flight in the form of the paper's Figs. 8-13: desired and flown x, y, z;
tracking error; attitude; rotor commands; speed. Matplotlib with the Agg backend."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def flight_figures(log: Mapping[str, np.ndarray], out_dir: str | Path, prefix: str = "") -> list[Path]:
    """Writes the flight's figures as PNG files into ``out_dir``; returns their paths."""
    plt = _plt()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t = np.asarray(log["t"])
    pos, des = np.asarray(log["pos"]), np.asarray(log["pos_des"])
    written: list[Path] = []

    def save(fig: Any, name: str) -> None:
        p = out / f"{prefix}{name}.png"
        fig.tight_layout()
        fig.savefig(p, dpi=110)
        plt.close(fig)
        written.append(p)

    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    for k, (ax, label) in enumerate(zip(axes, "xyz")):
        ax.plot(t, des[:, k], "--", label=f"desired {label}")
        ax.plot(t, pos[:, k], label=f"flown {label}", alpha=0.8)
        ax.set_ylabel(f"{label} (m)")
        ax.legend(loc="best", fontsize=8)
    axes[-1].set_xlabel("time (s)")
    fig.suptitle("Desired and flown position (Figs. 8-9)")
    save(fig, "fig08_09_position")

    fig, ax = plt.subplots(figsize=(8, 5))
    ax.plot(des[:, 0], des[:, 1], "--", label="desired")
    ax.plot(pos[:, 0], pos[:, 1], label="flown", alpha=0.8)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")
    ax.legend()
    ax.set_title("Desired and flown path in the plane")
    save(fig, "fig09_path_xy")

    err = pos - des
    fig, ax = plt.subplots(figsize=(8, 4))
    for k, label in enumerate("xyz"):
        ax.plot(t, err[:, k] * 100, label=f"e{label}")
    ax.plot(t, np.linalg.norm(err, axis=1) * 100, "k", lw=0.8, label="|e|")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("tracking error (cm)")
    ax.legend(fontsize=8)
    ax.set_title("Tracking error (Fig. 10)")
    save(fig, "fig10_tracking_error")

    eul, eul_des = np.asarray(log["euler"]), np.asarray(log["euler_des"])
    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    for k, (ax, label) in enumerate(zip(axes, ("roll", "pitch", "yaw"))):
        ax.plot(t, eul_des[:, k], "--", label=f"desired {label}")
        ax.plot(t, eul[:, k], label=label, alpha=0.8)
        ax.set_ylabel("rad")
        ax.legend(fontsize=8)
    axes[-1].set_xlabel("time (s)")
    fig.suptitle("Attitude (Fig. 11)")
    save(fig, "fig11_attitude")

    rotor = np.asarray(log["rotor"])
    fig, ax = plt.subplots(figsize=(8, 4))
    for k in range(4):
        ax.plot(t, rotor[:, k], label=f"TF{k + 1}")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("rotor command TF (rad$^2$/s$^2$)")
    ax.legend(fontsize=8)
    ax.set_title("Rotor commands (Fig. 12)")
    save(fig, "fig12_rotor_commands")

    vel = np.asarray(log["vel"])
    fig, ax = plt.subplots(figsize=(8, 4))
    for k, label in enumerate("xyz"):
        ax.plot(t, vel[:, k], label=f"v{label}")
    ax.plot(t, np.asarray(log["speed"]), "k", lw=0.8, label="speed")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("m/s")
    ax.legend(fontsize=8)
    ax.set_title("Speed (Fig. 13)")
    save(fig, "fig13_speed")
    return written


PAPER_TABLE7 = [
    ("[5] PID, trial-and-error tuning", "Off-line ISE", "4.08 %", "30 cm then +-12 cm"),
    ("[15] PID, genetic tuning", "Off-line ISE", "7 %", "10 cm then +-4 cm"),
    ("[24] PID, PSO tuning", "On-line ISE", "1 %", "10 cm then +-5 cm"),
    ("paper: PID, CPSO tuning", "On-line MSE", "2 %", "10 cm then about zero"),
]


def table7(rows: list[tuple[str, str, str, str]]) -> str:
    """The paper's Table 7 (controller, performance index, overshoot, transient and
    steady-state error) with our rows below the paper's."""
    head = ("controller", "performance index", "overshoot", "transient and steady-state error")
    allrows = [head, *PAPER_TABLE7, *rows]
    w = [max(len(r[i]) for r in allrows) for i in range(4)]
    line = lambda r: "| " + " | ".join(c.ljust(w[i]) for i, c in enumerate(r)) + " |"  # noqa: E731
    sep = "|" + "|".join("-" * (x + 2) for x in w) + "|"
    return "\n".join([line(head), sep, *(line(r) for r in allrows[1:])])


def table7_row(name: str, metrics: Mapping[str, Any], cruise_altitude: float, tuning: str) -> tuple[str, str, str, str]:
    """Our flight as a Table 7 row: altitude overshoot as a percentage of the cruise altitude;
    the largest 3-D tracking error after take-off, then its RMS. ``tuning`` names how the
    gains were set (the performance index column)."""
    over = 100.0 * metrics["altitude_overshoot"] / cruise_altitude
    return (
        name,
        tuning,
        f"{over:.2f} %",
        f"{metrics['max_tracking_error'] * 100:.2f} cm max, {metrics['rms_tracking_error'] * 100:.3f} cm RMS",
    )
