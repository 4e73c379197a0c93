"""Registration of every environment id in the ``impedance_envs/`` namespace.

One table for the whole package, so ``tests/test_registered_envs.py`` sees each env the moment it is
added here. Entry points are strings, so registering imports nothing heavy.
"""

from __future__ import annotations

import gymnasium as gym

NAMESPACE = "impedance_envs"

#: id (without namespace) -> keyword arguments of :func:`gymnasium.register`.
ENV_SPECS: dict[str, dict] = {}


def register_envs() -> None:
    for name, spec in ENV_SPECS.items():
        env_id = f"{NAMESPACE}/{name}"
        if env_id not in gym.registry:
            gym.register(id=env_id, **spec)

# --- Brown (1985) gripper (issue 3): 1 ms agent period, physics step 20 us ---
ENV_SPECS.update({
    "GripperGrasp-v0": dict(entry_point="impedance_envs.gripper.envs:GripperGraspEnv",
                            vector_entry_point="impedance_envs.gripper.envs:GripperGraspVectorEnv",
                            max_episode_steps=500),
    "GripperTransport-v0": dict(entry_point="impedance_envs.gripper.envs:GripperTransportEnv",
                                vector_entry_point="impedance_envs.gripper.envs:GripperTransportVectorEnv",
                                max_episode_steps=500),
    "GripperPosition-v0": dict(entry_point="impedance_envs.gripper.envs:GripperPositionEnv",
                               vector_entry_point="impedance_envs.gripper.envs:GripperPositionVectorEnv",
                               max_episode_steps=200),
})

# --- Kazerooni (1988) active RCC (issue 4): 2 ms agent period (2 control periods of 1 ms) ---
ENV_SPECS.update({
    "RccContact-v0": dict(entry_point="impedance_envs.rcc.envs:RccContactEnv", max_episode_steps=300),
    "RccDeburr-v0": dict(entry_point="impedance_envs.rcc.envs:RccDeburrEnv", max_episode_steps=1650),
})
