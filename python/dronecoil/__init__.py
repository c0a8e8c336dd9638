"""dronecoil from Python: drones flying close to wireless-charging coils.

The simulator is Rust (rapier3d physics, per-rotor ground effect from ray casts, motor and
current models, coils and their mutual inductance, regulated chargers, batteries); this package
drives it:

- :class:`World` — ``World.load(path, overrides={...})`` or ``World.from_dict({...})``;
- :class:`Simulation` — ``step(n)``, ``state(name)`` (a dict keyed like the vehicle's
  ``timeseries.csv`` columns, NumPy arrays for vectors), ``set_setpoint``, ``command_rotors``,
  ``run(out=..., record=...)``;
- :class:`BatchSim` — n seeded copies stepped together on every core, ``(n, ...)`` arrays;
- :func:`sizing` and :func:`coupling` — paper 001's hover power and battery sizing, and the
  coupling of a pad and a receiver over a range of gaps;
- :mod:`dronecoil.envs` — the Gymnasium environment ``dronecoil/PadHover-v0`` (needs
  ``gymnasium``: ``pip install './python[gym]'``).

Errors raise :class:`DronecoilError` (a file that is not valid: :class:`WorldError`, with
``path`` and ``line``; a run that cannot go on: :class:`SimulationError`; a bad command:
:class:`CommandError`).
"""

from __future__ import annotations

import json
import os
from typing import Any, Dict, Optional, Sequence, Union

import numpy as np

from . import _dronecoil
from ._dronecoil import (
    BatchSim,
    CommandError,
    DronecoilError,
    Simulation,
    SimulationError,
    World,
    WorldError,
    __version__,
    assets_dir,
    has_rerun,
)

__all__ = [
    "BatchSim",
    "CommandError",
    "DronecoilError",
    "Simulation",
    "SimulationError",
    "World",
    "WorldError",
    "__version__",
    "assets_dir",
    "coupling",
    "has_rerun",
    "run",
    "shipped_world",
    "sizing",
]

PathLike = Union[str, "os.PathLike[str]"]


def shipped_world(name: str = "pad_hover") -> str:
    """The path of a world shipped inside the package (``pad_hover``, ``bench_hover_pitch``),
    written with the models it uses into :func:`assets_dir` on first use."""
    path = os.path.join(assets_dir(), "worlds", f"{name}.toml")
    if not os.path.exists(path):
        raise WorldError(f"{path}: no shipped world `{name}` (pad_hover, bench_hover_pitch)")
    return path


def run(
    world: Union[World, PathLike],
    out: Optional[PathLike] = None,
    record: Optional[PathLike] = None,
    threads: int = 1,
    overrides: Optional[Dict[str, Any]] = None,
) -> Dict[str, Any]:
    """Runs a world to its duration as ``dronecoil run`` does, writing its outputs to ``out``
    (and a Rerun recording to ``record`` in a build with the ``rerun`` feature); returns the
    metrics ``{"world": ..., "vehicles": {name: ...}, "error": ..., "warnings": [...]}``."""
    if not isinstance(world, World):
        world = World.load(os.fspath(world), overrides)
    elif overrides:
        raise CommandError("overrides apply to a world path, not to a loaded World")
    sim = Simulation(world)
    return sim.run(
        out=None if out is None else os.fspath(out),
        record=None if record is None else os.fspath(record),
        threads=threads,
    )


def sizing(vehicle_file: PathLike) -> Dict[str, Any]:
    """Paper 001's hover power, endurance and best-endurance battery of a vehicle file
    (``models/vehicles/*.toml``), as ``dronecoil sizing --json`` prints them."""
    return json.loads(_dronecoil.sizing_json(os.fspath(vehicle_file)))


def coupling(
    world: Union[World, PathLike],
    gaps_m: Sequence[float] = tuple(np.round(np.arange(0.05, 0.2001, 0.01), 6)),
    vehicle: Optional[str] = None,
    offset_m: float = 0.0,
    tilt_rad: float = 0.0,
) -> Dict[str, Any]:
    """The coupling of the world's first transmitter and a vehicle's receiver at each gap:
    the coils' ``l1_h``, ``l2_h``, ``q1``, ``q2``, ``frequency_hz`` and, as NumPy arrays over
    the gaps, ``gap_m``, ``mutual_h`` (signed), ``k`` (magnitude), ``eta_max``, ``p_load_w``
    and — on a regulated link — ``i1_a``, ``v_dc_v``, ``pad_state``, ``eta_chain``; what
    ``dronecoil coupling`` prints."""
    if not isinstance(world, World):
        world = World.load(os.fspath(world))
    c = json.loads(
        _dronecoil.coupling_json(
            world, [float(g) for g in gaps_m], vehicle, float(offset_m), float(tilt_rad)
        )
    )
    points = c.pop("points")
    for key in ("gap_m", "mutual_h", "k", "eta_max", "p_load_w"):
        c[key] = np.array([p[key] for p in points], dtype=float)
    if c.get("inverter") is not None:
        c["i1_a"] = np.array([p["chain"]["i1_a"] for p in points], dtype=float)
        c["v_dc_v"] = np.array([p["chain"]["v_dc_v"] for p in points], dtype=float)
        c["pad_state"] = [p["chain"]["pad_state"] for p in points]
        c["eta_chain"] = np.array([p["eta_chain"] for p in points], dtype=float)
    else:
        c["optimal_load_ohm"] = np.array([p["optimal_load_ohm"] for p in points], dtype=float)
        c["eta_at_load"] = np.array([p["eta_at_load"] for p in points], dtype=float)
    return c
