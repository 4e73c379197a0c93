"""Registration of every environment id in the ``impedance_envs/`` namespace with Gymnasium.

The ids and their entry points come from the one table :data:`impedance_envs.registry.ENVS`, so
``tests/test_registered_envs.py`` sees each env the moment a record is added there. Entry points are strings, so
registering imports nothing heavy.
"""

from __future__ import annotations

import gymnasium as gym

from impedance_envs.registry import ENVS, NAMESPACE

__all__ = ["NAMESPACE", "register_envs"]


def register_envs() -> None:
    for r in ENVS:
        if r.id not in gym.registry:
            gym.register(id=r.id, **r.register_kwargs())
