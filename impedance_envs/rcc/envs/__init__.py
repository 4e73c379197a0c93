"""Gymnasium environments of the active RCC (Kazerooni 1988): the agent schedules the compensator H of
Fig. 11 while the MuJoCo linkage and its digital impedance controller run underneath.

* :mod:`~impedance_envs.rcc.envs.base` -- the shared action (H_n, H_t, normal corner), its maps, the
  stability projection, rendering (:class:`~impedance_envs.rcc.envs.base._RccEnv`);
* :mod:`~impedance_envs.rcc.envs.contact` -- ``RccContact-v0`` (:class:`RccContactEnv`);
* :mod:`~impedance_envs.rcc.envs.deburr` -- ``RccDeburr-v0`` (:class:`RccDeburrEnv`).
"""

from impedance_envs.rcc.envs.base import (
    ACTION_NAMES,
    CORNER_RANGE_HZ,
    H_N_MAX,
    H_T_MAX,
    MAX_FRAME_SKIP,
    PROJECTION_MARGIN,
    action_to_h,
    h_to_action,
)
from impedance_envs.rcc.envs.contact import RccContactEnv
from impedance_envs.rcc.envs.deburr import RccDeburrEnv

__all__ = ["ACTION_NAMES", "CORNER_RANGE_HZ", "H_N_MAX", "H_T_MAX", "MAX_FRAME_SKIP", "PROJECTION_MARGIN",
           "RccContactEnv", "RccDeburrEnv", "action_to_h", "h_to_action"]
