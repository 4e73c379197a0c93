"""Gymnasium environments of the active RCC (Kazerooni 1988): the agent schedules the compensator H of
Fig. 11 while the MuJoCo linkage and its digital impedance controller run underneath.

* :mod:`~impedance_envs.rcc.envs.base` -- the shared action (H_n, H_t, normal corner), its maps, the
  stability projection, rendering (:class:`~impedance_envs.rcc.envs.base._RccEnv`);
* :mod:`~impedance_envs.rcc.envs.contact` -- ``RccContact-v0`` (:class:`RccContactEnv`);
* :mod:`~impedance_envs.rcc.envs.deburr` -- ``RccDeburr-v0`` (:class:`RccDeburrEnv`);
* :mod:`~impedance_envs.rcc.envs.vector` -- both batched (:class:`RccContactVectorEnv`,
  :class:`RccDeburrVectorEnv`), one compiled call for the control periods of every env.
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
from impedance_envs.rcc.envs.vector import RccContactVectorEnv, RccDeburrVectorEnv

__all__ = ["ACTION_NAMES", "CORNER_RANGE_HZ", "H_N_MAX", "H_T_MAX", "MAX_FRAME_SKIP", "PROJECTION_MARGIN",
           "RccContactEnv", "RccContactVectorEnv", "RccDeburrEnv", "RccDeburrVectorEnv", "action_to_h", "h_to_action"]
