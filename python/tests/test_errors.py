"""Bad input raises a Python exception that names the file and the line."""

from __future__ import annotations

import dronecoil
import pytest


def test_a_malformed_world_raises_with_its_file_and_line(tmp_path):
    path = tmp_path / "broken.toml"
    path.write_text('dt_s = 0.001\nduration_s = 1.0\n[[vehicle]\nname = "q"\n')
    with pytest.raises(dronecoil.WorldError) as e:
        dronecoil.World.load(path)
    assert f"{path}:3:" in str(e.value)
    assert e.value.path == str(path) and e.value.line == 3


def test_a_non_physical_value_names_its_line_and_field(root, tmp_path):
    src = (root / "worlds" / "bench_hover_pitch.toml").read_text()
    src = src.replace("dt_s = 0.001", "dt_s = -0.001").replace('"../models/', f'"{root}/models/')
    path = tmp_path / "negative_dt.toml"
    path.write_text(src)
    with pytest.raises(dronecoil.WorldError) as e:
        dronecoil.World.load(path)
    line = next(i for i, l in enumerate(src.splitlines(), 1) if l.startswith("dt_s"))
    assert f":{line}:" in str(e.value) and "dt_s" in str(e.value)
    assert e.value.line == line


def test_an_override_of_an_unknown_vehicle_lists_the_known_ones(root):
    with pytest.raises(dronecoil.WorldError, match="bench"):
        dronecoil.World.load(
            root / "worlds" / "bench_hover_pitch.toml", {"vehicle.nope.start.z_m": 0.2}
        )


def test_a_misspelt_override_is_named_as_given_with_the_closest_key(root):
    with pytest.raises(dronecoil.WorldError, match="did you mean `feedback`") as e:
        dronecoil.World.load(
            root / "worlds" / "bench_hover_pitch.toml",
            {"vehicle.bench.control.feedbak": "estimate"},
        )
    assert "override `vehicle.bench.control.feedbak=" in str(e.value)
    # Not a line of the file, which the override did not write.
    assert e.value.line is None


def test_commands_to_an_unknown_vehicle_or_the_wrong_rotor_count_raise(root):
    sim = dronecoil.Simulation(dronecoil.World.load(root / "worlds" / "pad_hover.toml"))
    with pytest.raises(dronecoil.CommandError, match="quad"):
        sim.state("nope")
    with pytest.raises(dronecoil.DronecoilError):
        sim.command_rotors("quad", [500.0, 500.0])
    with pytest.raises(dronecoil.DronecoilError):
        sim.command_rotors("quad", [500.0, float("nan"), 500.0, 500.0])
    with pytest.raises(dronecoil.CommandError):
        sim.set_setpoint("quad", z_m=0.3)


def test_a_dict_world_with_an_unknown_field_is_refused():
    with pytest.raises(dronecoil.WorldError, match="bogus"):
        dronecoil.World.from_dict({"duration_s": 1.0, "bogus": 3})
