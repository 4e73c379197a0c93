"""Start a policy at a fixed action: residual policy learning from the tuned constant baseline.

``init_action: tuned`` in a hyperparameter entry (or ``--hp init_action=tuned``; a list of numbers gives the
action itself) makes the freshly built model's deterministic action equal that action for every observation:
the last layer of the policy mean is zeroed and its bias set to the action in the policy's coordinates
(PPO: the action itself, the Gaussian mean acts in the env's action box; SAC: atanh of the action scaled to
[-1, 1], its squashed mean; ARS: the action itself for its default clipped output, atanh of the scaled action
with ``squash_output: true``, and the search point ``w`` re-read from the policy, since ARS perturbs ``w``).
The first policy then IS the tuned fixed-gain baseline (:class:`impedance_envs.baselines.TunedFixedBaseline`,
the CMA-ES result shipped in ``impedance_envs/baselines/tuned/<Env>.json``), and learning only has to find
the object-dependent deviation from it (the hidden layers still get gradients once the zeroed layer moves).
Exploration is set as usual by ``policy_kwargs.log_std_init`` (ARS: ``delta_std``). A resumed run loads
its parameters from the checkpoint, so the option only acts when a run starts.
"""

from __future__ import annotations

from typing import Any

import numpy as np

#: env kwargs that change what an action means: the tuned values hold only for the kwargs they were tuned with.
ACTION_KWARGS = ("action_mode", "control_reference", "common_mode_acceleration", "residual_scale", "reference_scale")
#: largest |tanh| a squashed policy's mean is set to (atanh(1) is infinite)
SQUASH_LIMIT = 0.999


def resolve_init_action(spec: Any, env_id: str, env_kwargs: dict | None, shape: tuple[int, ...]) -> np.ndarray:
    """The action ``init_action: <spec>`` asks for: ``"tuned"`` (the env's shipped tuned action) or a list."""
    if spec == "tuned":
        from impedance_envs.baselines.tuned import tuned_values

        values = tuned_values(env_id)
        tuned_kw = values.get("env_kwargs") or {}
        for key in ACTION_KWARGS:
            if (env_kwargs or {}).get(key, tuned_kw.get(key)) != tuned_kw.get(key):
                raise ValueError(f"init_action: tuned: the tuned action of {env_id} holds for env_kwargs "
                                 f"{tuned_kw}; the run sets {key}={env_kwargs[key]!r}, which changes what an "
                                 "action means")
        action = np.asarray(values["action"], dtype=float)
    elif isinstance(spec, (list, tuple)) and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                                 for v in spec):
        action = np.asarray(spec, dtype=float)
    else:
        raise ValueError(f"init_action must be 'tuned' or a list of numbers, got {spec!r}")
    if action.shape != tuple(shape) or not np.all(np.isfinite(action)):
        raise ValueError(f"init_action: expected {tuple(shape)} finite values (the action space), got "
                         f"{action.tolist()}")
    return action


def set_initial_action(model, action: np.ndarray) -> None:
    """Zero the last layer of ``model``'s policy mean and set its bias so the deterministic action is
    ``action`` (clipped to the action box) for every observation. PPO/A2C, SAC and ARS (:mod:`train.ars`)."""
    import torch as th
    from stable_baselines3.common.policies import ActorCriticPolicy

    policy = model.policy
    low, high = model.action_space.low, model.action_space.high
    action = np.clip(np.asarray(action, dtype=float), low, high)
    if isinstance(policy, ActorCriticPolicy):
        layer, bias = policy.action_net, action
    elif hasattr(policy, "actor") and hasattr(policy.actor, "mu") and isinstance(policy.actor.mu, th.nn.Linear):
        scaled = np.clip(policy.scale_action(action), -SQUASH_LIMIT, SQUASH_LIMIT)
        layer, bias = policy.actor.mu, np.arctanh(scaled)
    elif hasattr(model, "sync_weights") and isinstance(getattr(policy, "action_net", None), th.nn.Sequential):
        # ARS: the action net is Linear layers (and a Tanh after the last one when its output is squashed)
        layer = [m for m in policy.action_net if isinstance(m, th.nn.Linear)][-1]
        if layer.bias is None:
            raise ValueError("init_action: the ARS policy has no output bias (LinearPolicy's default "
                             "with_bias=False); set policy_kwargs: {with_bias: true}")
        if policy.squash_output:
            bias = np.arctanh(np.clip(policy.scale_action(action), -SQUASH_LIMIT, SQUASH_LIMIT))
        else:
            bias = action
    else:
        raise ValueError(f"init_action: {type(model).__name__} with {type(policy).__name__} is not supported "
                         "(PPO, A2C, SAC, ARS)")
    with th.no_grad():
        layer.weight.zero_()
        layer.bias.copy_(th.as_tensor(bias, dtype=layer.bias.dtype))
    if hasattr(model, "sync_weights"):  # ARS searches around its own copy of the parameters
        model.sync_weights()


def set_initial_parameters(model, values: Any) -> None:
    """``init_parameters: [w_1, ..., w_n]``: the policy's whole parameter vector (in the order of
    ``torch.nn.utils.parameters_to_vector(policy.parameters())``; a linear policy without bias: the weight
    matrix row by row, one row per action) for the searches of :mod:`train.ars` and :mod:`train.cmaes`, whose
    start point it is -- e.g. a hand-designed schedule the search refines. Other algorithms are refused."""
    import torch as th

    if not hasattr(model, "sync_weights"):
        raise ValueError(f"init_parameters: only for ars and cmaes (their search point), not {type(model).__name__}")
    n = sum(p.numel() for p in model.policy.parameters())
    if not (isinstance(values, (list, tuple)) and len(values) == n and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and np.isfinite(v) for v in values)):
        raise ValueError(f"init_parameters: expected a list of {n} finite numbers (the policy's parameters), got "
                         f"{values!r}")
    with th.no_grad():
        th.nn.utils.vector_to_parameters(th.as_tensor(values, dtype=th.float32), model.policy.parameters())
    model.sync_weights()
