"""One record per environment: everything the package, ``train/`` and ``eval/`` need to know about an env id.

Adding an env is adding one :class:`EnvRecord` to :data:`ENVS`: :mod:`impedance_envs._registration` registers
it with Gymnasium, :mod:`eval.compare` reads its baselines, criteria and composite score, :mod:`eval.tune` and
:mod:`eval.oracle` its composite score, :mod:`train.envs` its batched SB3 adapter, and the registry-driven tests
(tests/test_registered_envs.py, tests/test_fuzz.py, tests/test_learning_tasks.py) test it from then on.

Every reference to code is a ``"module:name"`` string, so importing this module imports nothing heavy (no numba
kernel, no MuJoCo model).
"""

from __future__ import annotations

import math

from collections.abc import Mapping
from dataclasses import dataclass, field

NAMESPACE = "impedance_envs"

#: A composite score: (human-readable definition, [(metric, scale, cap), ...]); see :class:`EnvRecord`.
Composite = tuple[str, list[tuple[str, float, float]]]


@dataclass(frozen=True)
class EnvRecord:
    """One registered env.

    * ``id`` -- the full Gymnasium id, ``impedance_envs/<Name>-v<k>``;
    * ``entry_point``, ``vector_entry_point`` (its batched ``gymnasium.vector.VectorEnv``, optional),
      ``max_episode_steps`` -- the :func:`gymnasium.register` arguments;
    * ``baselines`` -- name -> ("module:Class", env kwargs it needs). :mod:`eval.compare` builds ``Class(env)``
      on an env made with those kwargs over ``--env-kwargs`` (the task and its objects are the same; only the
      action parametrization differs, e.g. the naive step input sets gains and commands directly);
    * ``criteria`` -- what "beats the baseline" means: every ``primary`` metric significantly better (the paired
      95 % interval of agent - reference entirely on the good side) and no ``guard`` metric significantly
      worse; each as (metric, +1 if higher is better else -1);
    * ``guard_margins`` -- metric -> non-inferiority margin (in the metric's units, >= 0) for guards whose
      differences below some size mean nothing for the task: such a guard counts as worse only when its paired
      95 % interval lies entirely beyond the margin (default 0: any significant worsening fails);
    * ``composite`` -- the composite score, lower is better: the sum over the terms of min(|metric| / scale,
      cap) (a term "1-<metric>" uses 1 - metric, so a failed episode pays 1; inf counts as the cap); a
      diverged episode scores every cap, the worst total. Scales are the tolerances the env's success uses or
      its default episode duration (settle times). One definition (:func:`composite_score`) used by eval.tune
      (the tuned baseline's objective), eval.oracle (the per-object search), the report (``composite`` row,
      headroom), GripperPosition-v0's reward (its terminal ``composite`` term settles the return to minus
      this score) and tests/test_learning_tasks.py;
    * ``batched_adapter`` -- "module:function(env_id, n_envs, seed, **env_kwargs)" building the SB3 VecEnv over
      the env's own batched VectorEnv (the env package owns the adapter; SB3 needs same-step autoreset).
    """

    id: str
    entry_point: str
    max_episode_steps: int
    vector_entry_point: str | None = None
    baselines: Mapping[str, tuple[str, Mapping]] = field(default_factory=dict)
    criteria: Mapping[str, list[tuple[str, int]]] | None = None
    composite: Composite | None = None
    batched_adapter: str | None = None
    guard_margins: Mapping[str, float] = field(default_factory=dict)

    def __post_init__(self):
        guards = {m for m, _ in (self.criteria or {}).get("guards", [])}
        for metric, margin in self.guard_margins.items():
            if metric not in guards:
                raise ValueError(f"{self.id}: guard_margins[{metric!r}]: not a guard of the criteria "
                                 f"(guards: {sorted(guards)})")
            if isinstance(margin, bool) or not isinstance(margin, (int, float)) or not 0 <= margin < math.inf:
                raise ValueError(f"{self.id}: guard_margins[{metric!r}] must be a finite number >= 0, got {margin!r}")

    def register_kwargs(self) -> dict:
        """Keyword arguments of :func:`gymnasium.register` (besides ``id``)."""
        kw = {"entry_point": self.entry_point, "max_episode_steps": self.max_episode_steps}
        if self.vector_entry_point is not None:
            kw["vector_entry_point"] = self.vector_entry_point
        return kw


# The baselines of each device, shared by its envs.
_GRIPPER_BASELINES = {
    "analog": ("impedance_envs.baselines:AnalogBaseline", {}),
    "naive": ("impedance_envs.baselines:NaiveBaseline", {"action_mode": "absolute", "control_reference": True}),
    "tuned": ("impedance_envs.baselines:TunedFixedBaseline", {}),
}
# "analog" is the paper's fixed compensator H (Sec. VI-B1) so one command line serves both devices.
_RCC_BASELINES = {
    "analog": ("impedance_envs.baselines:RccFixedHBaseline", {}),
    "fixed_h": ("impedance_envs.baselines:RccFixedHBaseline", {}),
    "contact_model": ("impedance_envs.baselines:RccContactModelBaseline", {}),
    "tuned": ("impedance_envs.baselines:TunedFixedBaseline", {}),
}
_GRIPPER_SB3 = "impedance_envs.gripper.envs.sb3:make_sb3_vec_env"
_RCC_SB3 = "impedance_envs.rcc.envs.sb3:make_sb3_vec_env"

ENVS: tuple[EnvRecord, ...] = (
    # --- Brown (1985) gripper: 1 ms agent period, physics step 20 us ---
    EnvRecord(
        id=f"{NAMESPACE}/GripperGrasp-v0",
        entry_point="impedance_envs.gripper.envs:GripperGraspEnv",
        vector_entry_point="impedance_envs.gripper.envs:GripperGraspVectorEnv",
        max_episode_steps=500,
        baselines=_GRIPPER_BASELINES,
        criteria={"primary": [("first_impact_error", -1)],
                  "guards": [("settle_time_capped", -1), ("grip_force_error", -1)]},
        composite=(
            "first_impact_error + grip_force_error_relative + settle_time/0.5 s + centering_error/1 cm "
            "+ chatter/(1000/s) + (1 - success)",
            [("first_impact_error", 1.0, 10.0), ("grip_force_error_relative", 1.0, 2.0), ("settle_time", 0.5, 1.0),
             ("centering_error", 0.01, 1.0), ("chatter", 1000.0, 1.0), ("1-success", 1.0, 1.0)]),
        batched_adapter=_GRIPPER_SB3,
    ),
    EnvRecord(
        id=f"{NAMESPACE}/GripperTransport-v0",
        entry_point="impedance_envs.gripper.envs:GripperTransportEnv",
        vector_entry_point="impedance_envs.gripper.envs:GripperTransportVectorEnv",
        max_episode_steps=500,
        baselines=_GRIPPER_BASELINES,
        criteria={"primary": [("grip_force_std", -1)],
                  "guards": [("grip_force_error", -1), ("centering_error", -1)]},
        composite=(
            "grip_force_error_relative + grip_force_std/target + centering_error/1 mm (cap 5) "
            "+ contact_lost_time/0.5 s + chatter/(1000/s) + (1 - success)",
            [("grip_force_error_relative", 1.0, 2.0), ("grip_force_std_relative", 1.0, 2.0),
             ("centering_error", 1e-3, 5.0), ("contact_lost_time", 0.5, 1.0), ("chatter", 1000.0, 1.0),
             ("1-success", 1.0, 1.0)]),
        batched_adapter=_GRIPPER_SB3,
    ),
    EnvRecord(
        id=f"{NAMESPACE}/GripperPosition-v0",
        entry_point="impedance_envs.gripper.envs:GripperPositionEnv",
        vector_entry_point="impedance_envs.gripper.envs:GripperPositionVectorEnv",
        max_episode_steps=200,
        baselines=_GRIPPER_BASELINES,
        criteria={"primary": [("chatter", -1)],
                  "guards": [("settle_time_capped", -1), ("final_position_error", -1)]},
        # 0.01 of the composite's unit for each term: two 1 ms control periods (the settle time's resolution is
        # one) and 1 % of the 0.1 mm settle tolerance (the 10-bit command DAC's step is ~40 um, Sec. II). Without
        # them the privileged oracle fails the verdict against tuned by 0.6 um (agents/zoo/GripperPosition-v0).
        guard_margins={"settle_time_capped": 2e-3, "final_position_error": 1e-6},
        composite=(
            "settle_time/0.2 s + final_position_error/0.1 mm (cap 10) + chatter/(100/s) (cap 5) + overshoot (cap 2) "
            "+ (1 - success)",
            [("settle_time", 0.2, 1.0), ("final_position_error", 1e-4, 10.0), ("chatter", 100.0, 5.0),
             ("overshoot", 1.0, 2.0), ("1-success", 1.0, 1.0)]),
        batched_adapter=_GRIPPER_SB3,
    ),
    # --- Kazerooni (1988) active RCC: 2 ms agent period (2 control periods of 1 ms) ---
    EnvRecord(
        id=f"{NAMESPACE}/RccContact-v0",
        entry_point="impedance_envs.rcc.envs:RccContactEnv",
        vector_entry_point="impedance_envs.rcc.envs:RccContactVectorEnv",
        max_episode_steps=300,
        baselines=_RCC_BASELINES,
        criteria={"primary": [("rms_force_error", -1)], "guards": [("settle_time_capped", -1)]},
        composite=(
            "rms_force_error + settle_time/0.6 s + force_ripple + separations/5 (cap 1) + (1 - success)",
            [("rms_force_error", 1.0, 2.0), ("settle_time", 0.6, 1.0), ("force_ripple", 1.0, 2.0),
             ("separations", 5.0, 1.0), ("1-success", 1.0, 1.0)]),
        batched_adapter=_RCC_SB3,
    ),
    EnvRecord(
        id=f"{NAMESPACE}/RccDeburr-v0",
        entry_point="impedance_envs.rcc.envs:RccDeburrEnv",
        vector_entry_point="impedance_envs.rcc.envs:RccDeburrVectorEnv",
        max_episode_steps=1650,
        baselines=_RCC_BASELINES,
        criteria={"primary": [("surface_error_rms", -1)], "guards": [("peak_normal_force", -1)]},
        composite=(
            "surface_error_rms/0.07 mm (cap 10) + (1 - within_tolerance) + stalls (cap 5) + 5 if not completed "
            "+ (1 - success)",
            [("surface_error_rms", 0.07, 10.0), ("1-within_tolerance", 1.0, 1.0), ("stalls", 1.0, 5.0),
             ("1-completed", 0.2, 5.0), ("1-success", 1.0, 1.0)]),
        batched_adapter=_RCC_SB3,
    ),
)

#: id -> record.
BY_ID: dict[str, EnvRecord] = {r.id: r for r in ENVS}
if len(BY_ID) != len(ENVS):
    raise RuntimeError("impedance_envs.registry.ENVS holds an id twice")


def record(env_id: str) -> EnvRecord | None:
    """The record of ``env_id``, or None for an env outside the registry (e.g. Gymnasium's Pendulum-v1)."""
    return BY_ID.get(env_id)


def composite_terms(env_id: str, metrics: dict) -> dict[str, float]:
    """Each term of the composite score (the record's ``composite``) of one episode's metrics: ``min(|metric| /
    scale, cap)`` by the term's name (``1-success`` for the success term), the cap where the metric is not
    finite; every term at its cap when the episode diverged. :func:`composite_score` is their sum."""
    composite = BY_ID[env_id].composite
    if composite is None:
        raise KeyError(f"{env_id} has no composite score")
    _, terms = composite
    if metrics.get("diverged"):
        return {name: float(cap) for name, _, cap in terms}
    out = {}
    for name, scale, cap in terms:
        if name.startswith("1-"):
            v = 1.0 - float(metrics[name[2:]])
        else:
            v = metrics.get(name)
            if v is None:
                raise KeyError(f"composite score of {env_id} needs the metric {name!r}")
            v = float(v)
        out[name] = float(cap) if not math.isfinite(v) else min(abs(v) / scale, cap)
    return out


def composite_score(env_id: str, metrics: dict) -> float:
    """The composite score (the record's ``composite``) of one episode's metrics (lower is better; diverged = the
    worst, the sum of the caps): the sum of :func:`composite_terms`."""
    return float(sum(composite_terms(env_id, metrics).values()))
