"""The Python package steps the same simulation as the command line: the Fig. 7 bench world
after 40 s has the CLI run's final state and metrics to 1e-9."""

from __future__ import annotations

import json

import dronecoil
import pytest
from conftest import run_cli


@pytest.fixture(scope="module")
def cli_run(cli, root, tmp_path_factory):
    out = tmp_path_factory.mktemp("cli") / "bench"
    r = run_cli(cli, "run", "worlds/bench_hover_pitch.toml", "--out", str(out))
    assert r.returncode == 0, r.stderr
    return json.loads((out / "bench" / "metrics.json").read_text())


def test_state_after_40_s_equals_the_cli_runs_final_state(cli_run, root):
    world = dronecoil.World.load(root / "worlds" / "bench_hover_pitch.toml")
    sim = dronecoil.Simulation(world)
    steps = round(world.duration_s / world.dt_s)
    sim.step(steps)
    assert sim.time_s == pytest.approx(40.0, abs=1e-9)
    state = sim.state("bench")
    final = cli_run["final_state"]
    for key in ("z_m", "pitch_rad", "rotor1_current_a", "rotor2_current_a", "z_est_m"):
        assert state[key] == pytest.approx(final[key], rel=1e-9, abs=1e-12), key
    assert state["z_m"] == pytest.approx(cli_run["z_final_m"], rel=1e-9)
    # Every column, not only the named ones.
    assert set(sim.columns("bench")) == set(final)
    for key, value in final.items():
        assert state[key] == pytest.approx(value, rel=1e-9, abs=1e-12), key


def test_python_run_gives_the_cli_runs_metrics(cli_run, root, tmp_path):
    m = dronecoil.run(root / "worlds" / "bench_hover_pitch.toml", out=tmp_path)
    assert m["error"] is None and m["world"]["completed"]
    b = m["vehicles"]["bench"]
    for key in ("z_track_rmse_m", "pitch_track_rmse_rad", "z_est_rmsd_m", "z_final_m"):
        assert b[key] == pytest.approx(cli_run[key], rel=1e-9), key
    assert b["rotor1_current_mean_a"] == pytest.approx(cli_run["rotor1_current_mean_a"], rel=1e-9)
    written = json.loads((tmp_path / "bench" / "metrics.json").read_text())
    assert written["final_state"] == pytest.approx(cli_run["final_state"], rel=1e-9)
    header = (tmp_path / "bench" / "timeseries.csv").read_text().splitlines()[0].split(",")
    assert header == dronecoil.Simulation(
        dronecoil.World.load(root / "worlds" / "bench_hover_pitch.toml")
    ).columns("bench")


def test_a_recording_without_the_rerun_feature_is_refused_by_name(root, tmp_path):
    if dronecoil.has_rerun():
        pytest.skip("this build writes recordings")
    with pytest.raises(dronecoil.DronecoilError, match="rerun"):
        dronecoil.run(root / "worlds" / "bench_hover_pitch.toml", record=tmp_path / "r.rrd")
