"""Baseline controllers as policies: each implements SB3's ``predict`` so that
``stable_baselines3.common.evaluation.evaluate_policy`` scores them exactly like trained agents."""

from impedance_envs.baselines.gripper import AnalogBaseline, NaiveBaseline  # noqa: E402

__all__ = ["AnalogBaseline", "NaiveBaseline"]

from impedance_envs.baselines.rcc import RccContactModelBaseline, RccFixedHBaseline  # noqa: E402

__all__ += ["RccContactModelBaseline", "RccFixedHBaseline"]
