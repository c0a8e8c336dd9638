"""Step paper 000's Fig. 7 bench world from Python and plot its height, pitch and the
current-based estimates with matplotlib.

    python python/examples/step_and_plot.py [OUT.png]

Runs the 40 s world in 4 ms samples (40,000 physics steps) and writes ``bench_fig7.png``.
"""

from __future__ import annotations

import sys

import matplotlib

matplotlib.use("Agg")
import dronecoil
import matplotlib.pyplot as plt
import numpy as np


def main(out: str = "bench_fig7.png") -> None:
    world = dronecoil.World.load(dronecoil.shipped_world("bench_hover_pitch"))
    sim = dronecoil.Simulation(world)
    keys = ("t_s", "z_m", "z_ref_m", "z_est_m", "pitch_rad", "pitch_ref_rad", "pitch_est_rad")
    rows = []
    while sim.time_s < world.duration_s - 1e-9:
        sim.step(4)
        s = sim.state("bench")
        rows.append([s[k] for k in keys])
    d = dict(zip(keys, np.array(rows).T))
    fig, (a, b) = plt.subplots(2, 1, sharex=True, figsize=(9, 6))
    a.plot(d["t_s"], d["z_ref_m"] * 100, "k--", label="reference")
    a.plot(d["t_s"], d["z_m"] * 100, label="z (truth)")
    a.plot(d["t_s"], d["z_est_m"] * 100, alpha=0.7, label="z from the motor currents")
    a.set_ylabel("height, cm")
    a.set_ylim(0, 40)
    a.legend(loc="upper right")
    b.plot(d["t_s"], np.degrees(d["pitch_ref_rad"]), "k--", label="reference")
    b.plot(d["t_s"], np.degrees(d["pitch_rad"]), label="pitch (truth)")
    b.plot(d["t_s"], np.degrees(d["pitch_est_rad"]), alpha=0.7, label="pitch from the currents")
    b.set_ylabel("pitch, deg")
    b.set_ylim(-1, 5)
    b.set_xlabel("time, s")
    b.legend(loc="upper right")
    fig.suptitle("dronecoil: the 2-DOF bench of paper 000 (Fig. 7), stepped from Python")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    rms = np.sqrt(np.mean((d["z_est_m"] - d["z_m"])[d["t_s"] > 5.0] ** 2))
    print(f"{len(rows)} samples, z estimate RMS error after 5 s: {rms * 1e3:.3f} mm -> {out}")


if __name__ == "__main__":
    main(*sys.argv[1:2])
