"""A random policy in the Gymnasium environment ``dronecoil/PadHover-v0``, and its throughput:
single environment steps per second (physics at 1 kHz, control at 100 Hz), then the vector
environment over ``BatchSim`` on every core.

    python python/examples/random_policy.py [STEPS]
"""

from __future__ import annotations

import sys
import time

import dronecoil.envs  # noqa: F401  (registers dronecoil/PadHover-v0)
import gymnasium as gym
import numpy as np
from dronecoil.envs import PadHoverVectorEnv


def main(steps: int = 5000) -> None:
    env = gym.make("dronecoil/PadHover-v0")
    env.action_space.seed(0)
    obs, _ = env.reset(seed=0)
    episodes, returns, ret = 0, [], 0.0
    t0 = time.perf_counter()
    for _ in range(steps):
        obs, r, term, trunc, info = env.step(env.action_space.sample())
        ret += r
        if term or trunc:
            episodes += 1
            returns.append(ret)
            ret = 0.0
            obs, _ = env.reset()
    dt = time.perf_counter() - t0
    print(
        f"single env: {steps} steps, {episodes} episodes (mean return {np.mean(returns):.1f}), "
        f"{steps / dt:,.0f} env-steps/s = {10 * steps / dt:,.0f} physics steps/s"
    )
    venv = PadHoverVectorEnv(num_envs=64)
    venv.action_space.seed(0)
    venv.reset(seed=0)
    n = max(steps // 64, 20)
    t0 = time.perf_counter()
    for _ in range(n):
        venv.step(venv.action_space.sample())
    dt = time.perf_counter() - t0
    print(
        f"vector env (64 copies): {n * 64 / dt:,.0f} env-steps/s = "
        f"{10 * n * 64 / dt:,.0f} vehicle-steps/s"
    )


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:2]))
