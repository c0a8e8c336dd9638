"""Stepping a world from Python: its state, setpoints, external rotor commands, worlds from
dicts, sizing and coupling against closed forms."""

from __future__ import annotations

import math

import dronecoil
import numpy as np
import pytest
from conftest import ROOT


def free_air_world(z_m: float = 3.0) -> dronecoil.World:
    # Far above the ground (beyond the rotors' ray cut-off, so out of ground effect).
    return dronecoil.World.from_dict(
        {
            "duration_s": 10.0,
            "seed": 1,
            "ground": {"half_extent_m": 10.0},
            "vehicle": [
                {
                    "name": "quad",
                    "model": "models/quadrotor.urdf",
                    "start": {"position_m": [0.0, 0.0, z_m]},
                }
            ],
        },
        base_dir=str(ROOT),
    )


def test_command_rotors_with_hover_speeds_holds_the_quadrotor_within_5_cm_for_5_s():
    sim = dronecoil.Simulation(free_air_world())
    omega = sim.hover_omega_rad_s("quad")
    # sqrt(W / (4 c_f)) from the model: 2.0 kg (models/quadrotor.urdf), c_f = 1.8054e-5.
    assert omega == pytest.approx(math.sqrt(2.0 * 9.81 / (4 * 1.8054e-5)), rel=2e-3)
    start = sim.state("quad")["position_m"].copy()
    worst = 0.0
    for _ in range(500):
        sim.command_rotors("quad", [omega] * 4)
        sim.step(10)
        worst = max(worst, float(np.linalg.norm(sim.state("quad")["position_m"] - start)))
    assert sim.time_s == pytest.approx(5.0)
    assert worst < 0.05, worst


def test_state_carries_every_csv_column_and_the_vectors():
    sim = dronecoil.Simulation(dronecoil.World.load(ROOT / "worlds" / "pad_hover.toml"))
    sim.step(200)
    s = sim.state("quad")
    for c in sim.columns("quad"):
        assert c in s and isinstance(s[c], float)
    assert s["position_m"].shape == (3,) and s["quaternion_xyzw"].shape == (4,)
    assert s["rotor_current_a"].shape == (4,)
    assert np.allclose(s["position_m"], [s["x_m"], s["y_m"], s["z_m"]])
    assert s["rotor_current_a"][2] == s["rotor3_current_a"]
    assert np.linalg.norm(s["quaternion_xyzw"]) == pytest.approx(1.0, abs=1e-6)
    vec = sim.state_vector("quad")
    assert vec.shape == (len(sim.columns("quad")),)
    assert vec[sim.columns("quad").index("gap_m")] == s["gap_m"]
    # The CSV's duplicated battery_v is given once.
    assert len(set(sim.columns("quad"))) == len(sim.columns("quad"))


def test_a_setpoint_moves_the_quadrotor_there():
    sim = dronecoil.Simulation(free_air_world())
    sim.set_setpoint("quad", position_m=[0.3, -0.2, 3.5])
    sim.step(8000)
    s = sim.state("quad")
    assert np.linalg.norm(s["position_m"] - [0.3, -0.2, 3.5]) < 0.02
    assert np.allclose(s["position_ref_m"], [0.3, -0.2, 3.5])


def test_overrides_reach_the_world():
    w = dronecoil.World.load(
        ROOT / "worlds" / "pad_hover.toml",
        {"seed": 99, "vehicle.quad.sensor.noise_std_a": 0.0, "duration_s": 2.5},
    )
    assert w.seed == 99 and w.duration_s == 2.5
    assert "noise_std_a = 0.0" in w.source


def test_sizing_gives_momentum_theorys_ideal_power():
    r = dronecoil.sizing(ROOT / "models" / "vehicles" / "quadrotor.toml")
    # P_ideal = n · T^1.5 / sqrt(2 ρ A) at T = W / n (Rankine–Froude).
    t = r["thrust_per_rotor_n"]
    n = 4  # models/vehicles/quadrotor.toml: rotors = 4
    radius = 0.1524  # 12-inch propellers
    p = n * t**1.5 / math.sqrt(2 * r["density_kg_m3"] * math.pi * radius**2)
    assert r["ideal_power_w"] == pytest.approx(p / n, rel=1e-6)  # per rotor
    assert r["endurance_min"] > 0


def test_coupling_falls_with_the_gap_and_its_eta_max_is_the_series_series_closed_form():
    c = dronecoil.coupling(ROOT / "worlds" / "bench_ipt_paper.toml", gaps_m=[0.05, 0.1, 0.15])
    assert np.all(np.diff(c["k"]) < 0), "k falls with the gap"
    assert np.all((c["k"] > 0) & (c["k"] < 1))
    assert np.all(c["eta_max"] < 1)
    # eta_max of a series–series link: k²Q1Q2 / (1 + sqrt(1 + k²Q1Q2))².
    x = c["k"] ** 2 * c["q1"] * c["q2"]
    assert np.allclose(c["eta_max"], x / (1 + np.sqrt(1 + x)) ** 2, rtol=1e-9)
