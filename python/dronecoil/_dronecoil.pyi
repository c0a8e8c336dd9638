"""Type stubs of the compiled extension (python/src/*.rs)."""

from __future__ import annotations

import os
from typing import Any, Dict, List, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

__version__: str

class DronecoilError(Exception):
    """Every error dronecoil raises."""

    path: Optional[str]
    line: Optional[int]

class WorldError(DronecoilError):
    """A file that cannot be read or is not valid; ``path`` and ``line`` name where."""

class SimulationError(DronecoilError):
    """A run that cannot go on: a diverging state, a pack at its cut-off."""

class CommandError(DronecoilError):
    """A command the vehicle cannot take."""

_Path = Union[str, "os.PathLike[str]"]

class World:
    """A parsed, validated world: its vehicles expanded and their models loaded."""

    @staticmethod
    def load(path: _Path, overrides: Optional[Dict[str, Any]] = None) -> World:
        """Reads and validates a world file; ``overrides`` maps dotted keys to values as
        ``dronecoil run --set KEY=VALUE`` does."""
    @staticmethod
    def from_dict(spec: Dict[str, Any], base_dir: Optional[_Path] = None) -> World:
        """A world from a dict shaped like a world file; paths relative to ``base_dir``."""
    @staticmethod
    def from_toml(text: str, base_dir: Optional[_Path] = None) -> World:
        """A world from the text of a world file; paths relative to ``base_dir``."""
    def with_seed(self, seed: int) -> World:
        """The same world with every random stream seeded from ``seed``."""
    @property
    def vehicles(self) -> List[str]: ...
    @property
    def path(self) -> "os.PathLike[str]": ...
    @property
    def duration_s(self) -> float: ...
    @property
    def dt_s(self) -> float: ...
    @property
    def seed(self) -> int: ...
    @property
    def source(self) -> str: ...

class Simulation:
    """One world stepped from Python."""

    def __init__(self, world: World) -> None: ...
    def step(self, n: int = 1) -> None:
        """Advances ``n`` physics steps."""
    @property
    def time_s(self) -> float: ...
    @property
    def dt_s(self) -> float: ...
    @property
    def steps(self) -> int: ...
    @property
    def vehicles(self) -> List[str]: ...
    def columns(self, name: str) -> List[str]:
        """The vehicle's ``timeseries.csv`` column names, in order."""
    def state(self, name: str) -> Dict[str, Any]:
        """Every CSV column as a float, plus NumPy arrays ``position_m``, ``quaternion_xyzw``,
        ``velocity_m_s``, ``rates_rad_s``, ``rpy_rad``, ``position_ref_m`` (multirotors) and
        ``rotor_omega_rad_s``, ``rotor_current_a``, ``rotor_current_meas_a``,
        ``rotor_height_m``, ``rotor_height_est_m``, ``rotor_thrust_n``."""
    def state_vector(self, name: str) -> npt.NDArray[np.float64]:
        """The CSV columns as one array, in ``columns(name)``'s order."""
    def set_setpoint(
        self,
        name: str,
        position_m: Optional[Sequence[float]] = None,
        yaw_rad: Optional[float] = None,
        z_m: Optional[float] = None,
        pitch_rad: Optional[float] = None,
    ) -> None:
        """A multirotor hovers at ``position_m``/``yaw_rad``; the bench holds ``z_m``/``pitch_rad``."""
    def command_rotors(self, name: str, omega_ref_rad_s: Sequence[float]) -> None:
        """Flies the vehicle on these rotor speed references (rad/s) until ``release_rotors``."""
    def release_rotors(self, name: str) -> None: ...
    def hover_omega_rad_s(self, name: str) -> float:
        """The rotor speed that holds the weight out of ground effect, rad/s."""
    def rotor_count(self, name: str) -> int: ...
    def contacts(self) -> List[Dict[str, Any]]: ...
    def run(
        self,
        out: Optional[_Path] = None,
        record: Optional[_Path] = None,
        threads: int = 1,
    ) -> Dict[str, Any]:
        """Runs to the world's duration writing what ``dronecoil run`` writes; returns the metrics."""

class BatchSim:
    """n seeded copies of a world stepped together on rayon."""

    def __init__(
        self,
        world: World,
        n: int,
        seeds: Optional[Sequence[int]] = None,
        vehicle: Optional[str] = None,
        columns: Optional[Sequence[str]] = None,
        substeps: int = 1,
        threads: int = 0,
        on_error: str = "raise",
        packed: bool = False,
    ) -> None:
        """``packed=True`` puts every copy side by side in one rapier world (a fleet: rapier's
        cost per step shared, for Monte Carlo from a common start; reset all together);
        otherwise each copy is its own world (reset one by one)."""
    def step(self, actions: Optional[npt.ArrayLike] = None) -> npt.NDArray[np.float64]:
        """Steps every copy ``substeps`` physics steps on rotor speed references
        ``actions`` ``(n, rotors)`` rad/s, each ≥ 0 (an array or anything ``np.asarray``
        takes; ``None``: their own controllers); returns ``(n, len(columns))``."""
    def observe(self) -> npt.NDArray[np.float64]: ...
    def reset(
        self,
        indices: Optional[Sequence[int]] = None,
        seeds: Optional[Sequence[int]] = None,
        warmup_steps: int = 0,
    ) -> npt.NDArray[np.float64]: ...
    def failed(self) -> npt.NDArray[np.bool_]: ...
    def errors(self) -> List[Optional[str]]: ...
    def time_s(self) -> npt.NDArray[np.float64]: ...
    def contact_counts(self) -> npt.NDArray[np.uint64]: ...
    def hover_omega_rad_s(self) -> float: ...
    def offsets_m(self) -> npt.NDArray[np.float64]:
        """Where each copy's origin lies, ``(n, 3)`` (zeros unless packed)."""
    @property
    def packed(self) -> bool: ...
    @property
    def spacing_m(self) -> Optional[float]: ...
    @property
    def columns(self) -> List[str]: ...
    @property
    def n(self) -> int: ...
    @property
    def rotors(self) -> int: ...
    @property
    def vehicle(self) -> str: ...
    @property
    def substeps(self) -> int: ...
    @property
    def seeds(self) -> List[int]: ...

def sizing_json(vehicle_file: _Path) -> str: ...
def coupling_json(
    world: World,
    gaps_m: Sequence[float],
    vehicle: Optional[str] = None,
    offset_m: float = 0.0,
    tilt_rad: float = 0.0,
) -> str: ...
def has_rerun() -> bool:
    """Whether this build writes Rerun recordings (the ``rerun`` feature)."""

def assets_dir() -> "os.PathLike[str]":
    """The folder of the shipped models and worlds, written on first use."""
