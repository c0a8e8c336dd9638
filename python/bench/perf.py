"""Throughput of dronecoil from Python (a benchmark script, not a test).

    python python/bench/perf.py [--quick]

Prints, on this machine:
  1. `Simulation.step()` called once per physics step from Python, on paper 000's bench
     world and on the pad-hover quadrotor; and `step(1000)` (the loop in Rust) for scale;
  2. the Gymnasium env `dronecoil/PadHover-v0` (physics 1 kHz, control 100 Hz) with a random
     policy: env-steps/s and physics steps/s, observation and reward included — the class
     itself, then through `gym.make` and its wrappers;
  3. `BatchSim` vehicle-steps/s at n = 64 and 256 on both cores, independent and packed, on the
     pad-hover world and on the Rust benchmark `fleet/quad_N`'s quadrotor (10 substeps a call,
     the vehicles' own controllers and the same with rotor commands).
"""

from __future__ import annotations

import os
import platform
import sys
import time

import dronecoil
import gymnasium as gym
import numpy as np
from dronecoil.envs import PadHoverEnv


def rate(fn, count: int, repeat: int = 3) -> float:
    best = 0.0
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = max(best, count / (time.perf_counter() - t0))
    return best


def main() -> None:
    quick = "--quick" in sys.argv
    k = 1 if quick else 5
    print(
        f"dronecoil {dronecoil.__version__}, Python {platform.python_version()}, "
        f"{os.cpu_count()} cores, {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}"
    )
    for name in ("bench_hover_pitch", "pad_hover"):
        w = dronecoil.World.load(dronecoil.shipped_world(name)).with_seed(1)
        sim = dronecoil.Simulation(w)
        sim.step(500)
        n = 20000 * k

        def one_by_one():
            for _ in range(n):
                sim.step()

        r1 = rate(one_by_one, n)
        r2 = rate(lambda: sim.step(n), n)
        print(
            f"Simulation.step() from Python, {name}: {r1:,.0f} steps/s "
            f"(step({n}) in Rust: {r2:,.0f})"
        )
    env = PadHoverEnv()
    env.action_space.seed(0)
    env.reset(seed=0)
    n = 4000 * k
    actions = [env.action_space.sample() for _ in range(n)]

    def episodes():
        for a in actions:
            _, _, term, trunc, _ = env.step(a)
            if term or trunc:
                env.reset()

    r = rate(episodes, n)
    print(
        f"PadHover-v0, random policy: {r:,.0f} env-steps/s = {10 * r:,.0f} physics steps/s "
        "(resets included)"
    )
    env = gym.make("dronecoil/PadHover-v0")
    env.action_space.seed(0)
    env.reset(seed=0)
    r = rate(episodes, n)
    print(
        f"  the same through gym.make (Gymnasium's checker and order-enforcing wrappers): "
        f"{r:,.0f} env-steps/s"
    )
    pad = dronecoil.World.load(dronecoil.shipped_world("pad_hover"))
    # The Rust benchmark fleet/quad_N's quadrotor: hovering at 1 m, 0.1 A noise, estimator on.
    fleet = dronecoil.World.from_dict(
        {
            "duration_s": 1000.0,
            "ground": {"half_extent_m": 60.0},
            "vehicle": [
                {
                    "name": "quad",
                    "model": "models/quadrotor.urdf",
                    "start": {"position_m": [0.0, 0.0, 1.0]},
                    "sensor": {"noise_std_a": 0.1},
                    "estimator": {"enabled": True, "ceiling_m": 0.45},
                }
            ],
        },
        base_dir=os.path.dirname(os.path.dirname(dronecoil.shipped_world("pad_hover"))),
    )
    for label, w in (("pad-hover", pad), ("fleet benchmark's quadrotor", fleet)):
        for packed in (False, True):
            for n in (64, 256):
                b = dronecoil.BatchSim(w, n, substeps=10, threads=0, packed=packed)
                calls = max(40 * k * 64 // n, 5)
                r_own = rate(lambda: [b.step(None) for _ in range(calls)], calls * n * 10)
                omega = np.full((n, 4), b.hover_omega_rad_s() * 0.985)
                b = dronecoil.BatchSim(w, n, substeps=10, threads=0, packed=packed)
                r_cmd = rate(lambda: [b.step(omega) for _ in range(calls)], calls * n * 10)
                form = "packed" if packed else "independent"
                print(
                    f"BatchSim {label}, n = {n}, {form}: {r_own:,.0f} vehicle-steps/s (own "
                    f"controllers), {r_cmd:,.0f} (rotor commands from NumPy)"
                )


if __name__ == "__main__":
    main()
