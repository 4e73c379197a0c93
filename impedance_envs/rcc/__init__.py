"""The active RCC of H. Kazerooni, "Direct-Drive Active Compliant End Effector (Active RCC)",
IEEE J. Robotics Automat. 4(3), 1988.

* :mod:`~impedance_envs.rcc.params` -- the frozen parameter record (SI) and the reading of Section VI.
* :mod:`~impedance_envs.rcc.model` -- MJCF of the 5-bar generated from the parameters; (A1), (A2), (2),
  (3), (4) and the same quantities measured from MuJoCo.
* :mod:`~impedance_envs.rcc.control` -- the impedance controller of Fig. 11 (G, S, H, E): servo design,
  transfer functions and the stability bounds (8), (11)-(14).
* :mod:`~impedance_envs.rcc.sim` -- the simulator :class:`~impedance_envs.rcc.sim.RccSim` (the controller
  at 1 kHz on the MuJoCo linkage; a compiled loop calling MuJoCo from numba, the Python loop as its reference).
* :mod:`~impedance_envs.rcc.environment` -- the environments the tool meets (:class:`.environment.SpringWall`).
* :mod:`~impedance_envs.rcc.figures` -- the experiments of Section VI and the paper-vs-simulation claims.
* :mod:`~impedance_envs.rcc.deburr` -- the deburring process of Section III.
* :mod:`~impedance_envs.rcc.envs` -- ``RccContact-v0`` (``envs.contact``) and ``RccDeburr-v0`` (``envs.deburr``) on
  their shared base (``envs.base``), batched (``envs.vector``, SB3 adapter ``envs.sb3``).

Importing this package imports MuJoCo but builds nothing.
"""
