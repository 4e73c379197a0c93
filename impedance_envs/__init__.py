"""Gymnasium environments and reference simulators for learned impedance control.

Devices (one subpackage each; the equations live there once):

* :mod:`impedance_envs.gripper` -- M. K. Brown, "A Controlled Impedance Robot Gripper",
  AT&T Tech. J. 64(4), 1985.
* :mod:`impedance_envs.rcc` -- H. Kazerooni, "Direct-Drive Active Compliant End Effector
  (Active RCC)", IEEE J. Robotics Automat. 4(3), 1988.

Importing the package registers every environment under the ``impedance_envs/`` namespace.
"""

from impedance_envs._numba_cache import configure_numba_cache

NUMBA_CACHE_DIR = configure_numba_cache()

from impedance_envs._registration import register_envs  # noqa: E402

__version__ = "0.1.0"

register_envs()
