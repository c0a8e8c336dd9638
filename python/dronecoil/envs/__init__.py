"""Gymnasium environments over dronecoil (needs ``gymnasium``).

Importing this module registers ``dronecoil/PadHover-v0``::

    import gymnasium as gym
    import dronecoil.envs  # registers the environment
    env = gym.make("dronecoil/PadHover-v0")

or, in one line, ``gym.make("dronecoil.envs:dronecoil/PadHover-v0")``. The vector form that
steps every copy in Rust on every core is :class:`PadHoverVectorEnv`.
"""

from __future__ import annotations

from .pad_hover import PadHoverEnv, PadHoverVectorEnv

__all__ = ["PadHoverEnv", "PadHoverVectorEnv", "register_envs"]


def register_envs() -> None:
    """Registers ``dronecoil/PadHover-v0`` with Gymnasium (done on import; safe to repeat)."""
    import gymnasium

    if "dronecoil/PadHover-v0" not in gymnasium.registry:
        gymnasium.register(
            id="dronecoil/PadHover-v0",
            entry_point="dronecoil.envs.pad_hover:PadHoverEnv",
            vector_entry_point="dronecoil.envs.pad_hover:PadHoverVectorEnv",
            max_episode_steps=None,
        )


register_envs()
