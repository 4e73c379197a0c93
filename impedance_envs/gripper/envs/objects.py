"""The held object of GripperGrasp-v0 and GripperTransport-v0: its distribution and the target-force
observation both tasks share."""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from impedance_envs._validation import check_options
from impedance_envs.gripper.envs.base import check_range
from impedance_envs.gripper.layout import K, T, observation_layout
from impedance_envs.gripper.params import FULLY_OPEN, Ball

#: Object distribution of the grasp tasks (unknown objects to grip): radius 0.5-2.5 cm, mass 0.05-1 kg,
#: stiffness log-uniform 1e2-1e6 N/m, damping log-uniform 0.01-100 N s/m, off centre by up to 1 cm (the Fig. 5
#: ball sits at +1 cm).
DEFAULT_RANGES = dict(radius_range=(0.005, 0.025), mass_range=(0.05, 1.0), stiffness_range=(1e2, 1e6),
                      damping_range=(0.01, 100.0), position_range=(-0.01, 0.01), target_force_range=(2.0, 20.0))
#: A target grip force is feasible only if each finger presses the ball by at most this fraction of its radius.
MAX_PENETRATION_FRACTION = 0.5
_LOG = ("stiffness_range", "damping_range")


class ObjectDistribution:
    """Samples the grasped ball and the target grip force; ``options`` fix any of them (reset options)."""

    def __init__(self, max_force: float = math.inf, **ranges):
        #: the largest grip force the drivers can hold, I_max * Km/rg (44 N with Sec. IV's data)
        self.max_force = max_force
        unknown = set(ranges) - set(DEFAULT_RANGES)
        if unknown:
            raise ValueError(f"unknown argument {sorted(unknown)[0]!r}")
        self.ranges = {}
        for name, default in DEFAULT_RANGES.items():
            self.ranges[name] = check_range(name, ranges.get(name, default), positive=name != "position_range")
        if self.ranges["target_force_range"][1] > max_force:
            raise ValueError(f"target_force_range {self.ranges['target_force_range']!r}: the upper end must be <= "
                             f"{max_force:.4g} N, the drivers' current limit times Km/rg")
        r_max = FULLY_OPEN - 1e-3  # a sampled ball is kept 1 mm inside the open fingers
        if self.ranges["radius_range"][1] >= r_max:
            raise ValueError(f"radius_range {self.ranges['radius_range']!r}: the upper end must be < {r_max} m "
                             f"(the open fingers are +-{FULLY_OPEN} m apart from the centre; 1 mm margin)")

    def sample(self, rng: np.random.Generator, options: dict | None, centered: bool = False) -> tuple[Ball, float]:
        options = check_options(options)
        unknown = set(options) - {"ball", "target_force"}
        if unknown:
            raise ValueError(f"unknown reset option {sorted(unknown)[0]!r}; known: 'ball', 'target_force'")
        values = {}
        for field in ("radius", "mass", "stiffness", "damping", "position"):
            lo, hi = self.ranges[f"{field}_range"]
            if f"{field}_range" in _LOG:
                values[field] = float(math.exp(rng.uniform(math.log(lo), math.log(hi))))
            else:
                values[field] = float(rng.uniform(lo, hi))
        if centered:
            values["position"] = 0.0
        given = options.get("ball")
        if isinstance(given, Ball):
            given = given.to_dict()
        if given is not None:
            if not isinstance(given, dict):
                raise ValueError(f"options['ball'] must be a dict of Ball fields or a Ball, got {given!r}")
            Ball.from_dict(dict(given))  # validates names and values
            values.update({key: float(v) for key, v in given.items()})
        # keep a sampled (not a given) position inside the open fingers
        if given is None or "position" not in given:
            room = FULLY_OPEN - values["radius"] - 1e-3
            values["position"] = float(np.clip(values["position"], -room, room))
        ball = Ball(**values)
        target = options.get("target_force")
        if target is None:
            target = float(rng.uniform(*self.ranges["target_force_range"]))
            target = min(target, MAX_PENETRATION_FRACTION * ball.stiffness * ball.radius)
        elif isinstance(target, bool) or not isinstance(target, (int, float)) or not math.isfinite(target) \
                or target <= 0:
            raise ValueError(f"options['target_force'] must be a finite number > 0, got {target!r}")
        elif target > self.max_force:
            raise ValueError(f"options['target_force'] = {target!r} N exceeds {self.max_force:.4g} N, the largest "
                             "grip the drivers can hold (current limit times Km/rg)")
        return ball, float(target)


#: Observation of the object tasks: the common entries, the target grip force, the time, the privileged ones.
OBS = observation_layout("TARGET_FORCE")


@nb.njit(cache=True, inline="always", error_model="numpy")
def observe_target_force(task, k, obs):
    """The task entry of the object tasks' observation (target grip force over ``K.FSCALE``); returns the index
    of the time entry that follows."""
    obs[OBS.TARGET_FORCE] = task[T.TARGET_FORCE] / k[K.FSCALE]
    return OBS.TIME
