"""One signal table: the Python state's scalar keys are the CSV header the command line writes,
for a bench, a multirotor with navigation sensors and a fleet vehicle on a regulated link."""

from __future__ import annotations

import csv

import dronecoil
import pytest
from conftest import run_cli


@pytest.mark.parametrize(
    ("world", "overrides", "vehicle"),
    [
        ("bench_ipt.toml", {}, "bench"),
        ("quad_patrol_wind.toml", {}, "quad"),
        (
            "quad_hover_pad.toml",
            {"vehicle.quad.count": 2, "coil.table.enabled": False},
            "quad2",
        ),
    ],
)
def test_state_keys_are_the_csv_header(cli, root, tmp_path, world, overrides, vehicle):
    args = ["run", f"worlds/{world}", "--duration", "0.05", "--out", str(tmp_path)]
    for k, v in overrides.items():
        args += ["--set", f"{k}={str(v).lower()}"]
    r = run_cli(cli, *args)
    assert r.returncode == 0, r.stderr
    with open(tmp_path / vehicle / "timeseries.csv", newline="") as f:
        header = next(csv.reader(f))
    w = dronecoil.World.load(root / "worlds" / world, overrides=overrides)
    sim = dronecoil.Simulation(w)
    sim.step(1)
    assert sim.columns(vehicle) == header
    state = sim.state(vehicle)
    scalars = [k for k, v in state.items() if isinstance(v, float)]
    assert scalars == header
