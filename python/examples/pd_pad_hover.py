"""A PD controller written in Python flies the quadrotor over its charging pad through
``command_rotors``: the built-in controller is off, the program reads the state every
millisecond, closes an altitude PID and attitude PDs around the hover and mixes them to the four
rotor speeds, holding the 0.1 m coil gap while the pad charges the pack.

    python python/examples/pd_pad_hover.py

The controller's model is nominal (2.0 kg, J = 0.0252 kg m², hubs at ±0.177 m, c_f = 1.8054e-5
from models/quadrotor.urdf and its sidecar); the integral takes up the ground effect's extra
thrust near the pad.
"""

from __future__ import annotations

import dronecoil
import numpy as np

MASS_KG, G, J, ARM_M, C_F = 2.0, 9.81, 0.0252, 0.1767767, 1.8054e-5


def main() -> None:
    world = dronecoil.World.load(dronecoil.shipped_world("pad_hover"))
    sim = dronecoil.Simulation(world)
    target_z = 0.155  # body origin for the 0.1 m gap
    integral = 0.0
    wz, wa = 3.0, 15.0
    print("   t s      z m    gap m       k  P_pack W")
    for k in range(8000):
        s = sim.state("quad")
        e = target_z - s["z_m"]
        integral += e * sim.dt_s
        thrust = MASS_KG * (G + 3 * wz**2 * e - 3 * wz * s["vz_m_s"] + wz**3 * integral)
        roll_ref = 0.2 * s["y_m"] + 0.3 * s["vy_m_s"]
        pitch_ref = -0.2 * s["x_m"] - 0.3 * s["vx_m_s"]
        tx = J * (wa**2 * (roll_ref - s["roll_rad"]) - 2 * wa * s["p_rad_s"])
        ty = J * (wa**2 * (pitch_ref - s["pitch_rad"]) - 2 * wa * s["q_rad_s"])
        # Rotors at (+a,+a), (-a,+a), (-a,-a), (+a,-a): the model's order.
        f = thrust / 4 + np.array([tx - ty, tx + ty, -tx + ty, -tx - ty]) / (4 * ARM_M)
        sim.command_rotors("quad", np.sqrt(np.maximum(f, 0.0) / C_F))
        sim.step()
        if k % 1000 == 999:
            print(
                f"{sim.time_s:6.2f} {s['z_m']:8.4f} {s['gap_m']:8.4f} {s['k']:7.4f}"
                f" {s['p_battery_in_w']:9.1f}"
            )
    s = sim.state("quad")
    assert abs(s["gap_m"] - 0.1) < 0.005, f"the gap drifted to {s['gap_m']:.4f} m"
    print(f"held the gap at {s['gap_m'] * 1e3:.1f} mm; state of charge {s['battery_soc']:.4f}")


if __name__ == "__main__":
    main()
