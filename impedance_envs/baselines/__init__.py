"""Baseline controllers as policies: each implements SB3's ``predict`` so that
``stable_baselines3.common.evaluation.evaluate_policy`` scores them exactly like trained agents.

* gripper (Brown 1985): :class:`AnalogBaseline` (the paper's best configuration), :class:`NaiveBaseline` (Fig. 5a)
* active RCC (Kazerooni 1988): :class:`RccFixedHBaseline` (the paper's fixed H), :class:`RccContactModelBaseline`
* every env: :class:`TunedFixedBaseline` (the best constant action on the training distribution, ``eval.tune``)
"""

from impedance_envs.baselines.gripper import AnalogBaseline, NaiveBaseline
from impedance_envs.baselines.rcc import RccContactModelBaseline, RccFixedHBaseline
from impedance_envs.baselines.tuned import TunedFixedBaseline

__all__ = ["AnalogBaseline", "NaiveBaseline", "RccContactModelBaseline", "RccFixedHBaseline", "TunedFixedBaseline"]
