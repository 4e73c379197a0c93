"""The compiled agent step of the RCC envs (impedance_envs/rcc/envs/kernel.py) and the removal solve of the
deburring process against plain Python references of the same formulas: the step as the envs computed it in Python
(action maps, contact tracking, reward terms with numpy's sums, observation, on the Python simulator loop) and
eq. (4) solved by the plain 48-step bisection. Whole episodes, single and batched, including diverging ones,
must agree bit for bit."""

from __future__ import annotations

import math

import numpy as np
import pytest

from impedance_envs._validation import check_action
from impedance_envs.rcc import deburr as D
from impedance_envs.rcc.deburr import DeburrParams
from impedance_envs.rcc.envs import RccContactEnv, RccDeburrEnv
from impedance_envs.rcc.envs.base import ACTION_NAMES, CORNER_RANGE_HZ, H_N_MAX, H_T_MAX
from impedance_envs.rcc.model import driving_map
from impedance_envs.rcc.sim import native_stepping_available, ramp_command

pytestmark = pytest.mark.skipif(not native_stepping_available(), reason="MuJoCo's shared library not found")

SHORT_DEBURR = DeburrParams(pass_length=0.004)


def _clip_obs(values) -> np.ndarray:
    return np.array([(v if v < 10.0 else 10.0) if v > -10.0 else -10.0 if v == v else 0.0 for v in values],
                    dtype=np.float32)


class _Reference:
    """The Python step shared by both references: the action maps on the env's h_max (``_act``, returning the
    simulator's command row), the periods, the rest (``_finish_step``), as the batched env calls them."""

    def reset(self, *, seed=None, options=None):
        obs, info = super().reset(seed=seed, options=options)
        self.r_step, self.r_h, self.r_a2 = 0, (0.0, 0.0, 2 * math.pi * CORNER_RANGE_HZ[1]), 1.0
        self._reset_reference()
        return self._ref_obs(), info

    def step(self, action):
        self.sim.run_command(*self._act(*check_action(action, (3,), labels=ACTION_NAMES).tolist()))
        return self._finish_step()

    step_count = property(lambda self: self.r_step)  # read by the batched env's max_episode_steps

    def _act(self, a0, a1, a2):
        lo, hi = math.log10(CORNER_RANGE_HZ[0]), math.log10(CORNER_RANGE_HZ[1])
        h_max = self.h_max
        self.r_h = (h_max[0] * 0.5 * (a0 + 1.0), h_max[1] * 0.5 * (a1 + 1.0),
                    2 * math.pi * 10 ** (lo + 0.5 * (a2 + 1.0) * (hi - lo)))
        self.r_a2 = a2
        return self._ref_command()


class _RefContact(_Reference, RccContactEnv):
    def _reset_reference(self):
        self.r_f_prev, self.r_contact, self.r_separations, self.r_forces = 0.0, False, 0, []

    _forces = property(lambda self: np.asarray(self.r_forces, dtype=float))
    _separations = property(lambda self: self.r_separations)

    def _ref_obs(self):
        sim, F = self.sim, self.target_force
        xt, xn = sim.endpoint()
        vn = sim.tachometer_velocity()[1]
        ft, fn = sim.force_reading
        h_n, h_t, _ = self.r_h
        return _clip_obs([xn / 1e-3, vn / 0.05, fn / 2.0, F / 2.0, (fn - F) / F,
                          ramp_command(self.APPROACH_SPEED, sim.time, self.COMMAND_MAX) / self.COMMAND_MAX,
                          h_n / H_N_MAX, h_t / H_T_MAX, self.r_a2, self.r_step / self.n_steps, xt / 1e-3, ft / 2.0])

    def _ref_command(self):
        h_n, h_t, corner = self.r_h
        return self.sim.command(self.frame_skip, 0.0, 0.0, h_t, h_n, corner, self.APPROACH_SPEED, self.COMMAND_MAX)

    def _finish_step(self):
        h_n, h_t, _ = self.r_h
        self.r_step += 1
        fn = self.sim.force_reading[1]
        diverged = self.sim.diverged or not math.isfinite(fn)
        separated = False
        if not diverged:
            f_wall = -self.sim.env_force[1]
            if fn > 0.5 * self.target_force and f_wall > 0.0:
                self.r_contact = True
            elif self.r_contact and f_wall <= 0.0:
                self.r_separations += 1
                self.r_contact = False
                separated = True
            self.r_forces.append(fn)
        truncated = (not diverged) and self.r_step >= self.n_steps
        metrics = self._metrics(diverged) if diverged or truncated else None
        F, N = self.target_force, self.n_steps
        if diverged:
            r_force = r_chat = 0.0
            r_div = -10.0
        else:
            r_force = -min(abs(fn - F) / F, 2.0) / N
            r_chat = -0.5 * min(abs(fn - self.r_f_prev) / F, 2.0) / N
            r_div = 0.0
            self.r_f_prev = fn
        r_sep = -0.2 if separated else 0.0
        r_succ = -self.SUCCESS_WEIGHT if truncated and not metrics["success"] else 0.0
        info = {"reward_force": r_force, "reward_chatter": r_chat, "reward_separation": r_sep,
                "reward_success": r_succ, "reward_diverged": r_div, "diverged": diverged, "contact_force": fn,
                "h_n": h_n, "h_t": h_t, "stability_bound": self._bound,
                "stability_violation": self._violation((0.0, self.wall.stiffness), h_n, h_t)}
        if metrics is not None:
            info["metrics"] = metrics
        obs = np.zeros(12, dtype=np.float32) if diverged else self._ref_obs()
        return obs, r_force + r_chat + r_sep + r_succ + r_div, diverged, truncated, info


class _RefDeburr(_Reference, RccDeburrEnv):
    def _reset_reference(self):
        self.r_final, self.r_stalls_seen, self.r_fn, self.r_w_min = 0, 0, [], 1.0

    _forces = property(lambda self: np.asarray(self.r_fn, dtype=float))
    _w_min = property(lambda self: self.r_w_min)

    def _ref_obs(self):
        sim, pr, dp = self.sim, self.process, self.dp
        xt, xn = sim.endpoint()
        vt, vn = sim.tachometer_velocity()
        ft, fn = sim.force_reading
        progress = (pr.base[0] + dp.lead_in) / (dp.pass_length + 2 * dp.lead_in)
        f = 1.0 / self.nominal_force
        h_n, h_t, _ = self.r_h
        return _clip_obs([xt / 1e-3, xn / 1e-3, vt / 0.02, vn / 0.02, 2.0 * ft * f, fn * f, progress,
                          pr.spindle_speed_ratio, h_n / H_N_MAX, h_t / H_T_MAX, self.r_a2, sim.force_filtered_n * f])

    def _ref_command(self):  # the simulator scales r_n by the program in every period (test_rcc_deburr)
        h_n, h_t, corner = self.r_h
        return self.sim.command(self.frame_skip, 0.0, self.command_depth, h_t, h_n, corner)

    def _finish_step(self):
        h_n, h_t, _ = self.r_h
        sim, pr, dp = self.sim, self.process, self.dp
        self.r_step += 1
        ft, fn = sim.force_reading
        finite = (not pr.faulted and math.isfinite(ft) and math.isfinite(fn) and math.isfinite(sim.force_filtered_n)
                  and math.isfinite(pr.omega) and sim.state_finite())
        diverged = sim.diverged or not finite
        completed = (not diverged) and pr.tool_x_max >= dp.pass_length + dp.lead_in
        n_x, inv_tol = len(pr.x), 1.0 / dp.tolerance
        new_final = min(max(int(math.floor((pr.tool_x_max - dp.wheel_radius - self.FINAL_MARGIN) / dp.cell)) + 1,
                            0), n_x)
        surf = 0.0
        if new_final > self.r_final and not diverged:
            surf = -float(np.sum(np.minimum(np.abs(pr.s[self.r_final:new_final]) * inv_tol, 5.0))) / n_x
            self.r_final = new_final
        if completed and self.r_final < n_x:
            surf -= float(np.sum(np.minimum(np.abs(pr.s[self.r_final:]) * inv_tol, 5.0))) / n_x
            self.r_final = n_x
        r_stall = -1.0 * (pr.stalls - self.r_stalls_seen)
        self.r_stalls_seen = pr.stalls
        lim = dp.normal_force_limit
        if diverged:
            r_force, r_div = 0.0, -10.0
        else:
            r_force = -min(max(fn - lim, 0.0) / lim, 5.0) / self.n_steps if fn > lim else 0.0
            r_div = 0.0
            self.r_fn.append(fn)
            self.r_w_min = min(self.r_w_min, pr.spindle_speed_ratio)
        terminated = diverged or completed
        truncated = (not terminated) and self.r_step >= self.max_steps
        info = {"reward_surface": surf, "reward_stall": r_stall, "reward_force": r_force, "reward_diverged": r_div,
                "diverged": diverged, "stalled": pr.stalled, "h_n": h_n, "h_t": h_t, "stability_bound": self._bound,
                "stability_violation": self._violation((1.0e3, dp.contact_stiffness), h_n, h_t)}
        if terminated or truncated:
            info["metrics"] = self._metrics(completed, diverged)
        obs = np.zeros(12, dtype=np.float32) if diverged else self._ref_obs()
        return obs, surf + r_stall + r_force + r_div, terminated, truncated, info


def _canon(x):
    """Every number by its bits and every container by its type, for an exact comparison."""
    if isinstance(x, dict):
        return {k: _canon(v) for k, v in x.items()}
    if isinstance(x, np.ndarray):
        return (x.dtype.str, x.shape, _canon(x.tolist()) if x.dtype == object else x.tobytes())
    if isinstance(x, (list, tuple)):
        return type(x).__name__, [_canon(v) for v in x]
    if isinstance(x, float):
        return x.hex()
    return type(x).__name__, repr(x)


def _rollout(env, seed, kick_at=None, extra=2, max_steps=3000, options=None):
    """reset + random actions (some beyond the box) until the episode ends, then ``extra`` steps more."""
    rng = np.random.default_rng(seed)
    out = [_canon(env.reset(seed=seed, options=options))]
    left = None
    for k in range(max_steps):
        if k == kick_at:  # a blow-up consistent with the loop closure: motor 1 at 1000 rad/s
            env.sim.data.qvel[:] = 1e3 * driving_map(env.sim.model, env.sim.data)[:, 0]
        r = env.step(rng.uniform(-1.2, 1.2, 3).astype(np.float32))
        out.append(_canon(r))
        if left is None and (r[2] or r[3]):
            left = extra
        if left is not None:
            if left == 0:
                break
            left -= 1
    return out


def _end_info(run):
    """The info of the step that ended the episode of :func:`_rollout` (two steps follow it)."""
    return run[-3][1][4]


def _assert_same(a, b):
    assert len(a) == len(b)
    for k, (x, y) in enumerate(zip(a, b, strict=True)):
        assert x == y, f"step {k} differs"


@pytest.mark.parametrize("seed,kick_at,kw", [(0, None, {}), (1, None, {"stability": "report", "frame_skip": 1}),
                                              (2, 7, {}), (3, 120, {"frame_skip": 3})])
def test_contact_compiled_step_equals_python_reference(seed, kick_at, kw):
    ref = _RefContact(**kw)
    ref.sim.compiled = False  # the Python simulator loop too
    a, b = _rollout(RccContactEnv(**kw), seed, kick_at), _rollout(ref, seed, kick_at)
    end = _end_info(a)
    assert end["diverged"] == ("bool", repr(kick_at is not None)) and "metrics" in end
    _assert_same(a, b)


@pytest.mark.parametrize("seed,kick_at,kw", [(0, None, {}), (1, None, {"stability": "report", "frame_skip": 1}),
                                              (2, 30, {}), (3, 250, {"frame_skip": 3})])
def test_deburr_compiled_step_equals_python_reference(seed, kick_at, kw):
    ref = _RefDeburr(deburr_params=SHORT_DEBURR, **kw)
    ref.sim.compiled = False
    env = RccDeburrEnv(deburr_params=SHORT_DEBURR, **kw)
    a, b = _rollout(env, seed, kick_at), _rollout(ref, seed, kick_at)
    end = _end_info(a)
    assert end["diverged"] == ("bool", repr(kick_at is not None))
    assert end["metrics"]["completed"] == ("bool", repr(kick_at is None))
    _assert_same(a, b)


@pytest.mark.parametrize("vec_name,ref_cls,kw,mode,cap", [
    ("RccContactVectorEnv", _RefContact, {}, "NextStep", None),
    ("RccContactVectorEnv", _RefContact, {}, "SameStep", 37),
    ("RccDeburrVectorEnv", _RefDeburr, {"deburr_params": SHORT_DEBURR}, "NextStep", 200),
    ("RccDeburrVectorEnv", _RefDeburr, {"deburr_params": SHORT_DEBURR}, "SameStep", 37)])
def test_batched_step_equals_python_reference(vec_name, ref_cls, kw, mode, cap):
    """The batched env's one compiled call per step (its infos read from the kernel's output rows) against the
    per-env path through the Python reference's pieces: both autoreset modes, episodes ended by the env, by
    ``max_episode_steps`` and by a divergence (env 1 kicked at step 60)."""
    from impedance_envs.rcc.envs import vector

    class RefVector(getattr(vector, vec_name)):
        env_class = ref_cls

    n, seed, steps = 3, 40, 560  # 300-step RccContact episodes, ~500-step RccDeburr passes (SHORT_DEBURR)
    rng = np.random.default_rng(seed)
    actions = rng.uniform(-1.2, 1.2, (steps, n, 3)).astype(np.float32)
    runs, ends = [], []
    for cls in (getattr(vector, vec_name), RefVector):
        venv = cls(n, autoreset_mode=mode, max_episode_steps=cap, **kw)
        assert venv._fused == (cls is not RefVector)
        out = [_canon(venv.reset(seed=seed))]
        for k, a in enumerate(actions):
            if k == 60:
                sim = venv.envs[1].sim
                sim.data.qvel[:] = 1e3 * driving_map(sim.model, sim.data)[:, 0]
            r = venv.step(a)
            out.append(_canon(r))
            ends.append((k, r[2].tolist(), r[3].tolist()))
        runs.append(out)
    _assert_same(*runs)
    ends = ends[:steps]
    assert ends[60][1][1]  # the kick diverged env 1
    assert sum(te + tr for _, term, trunc in ends for te, tr in zip(term, trunc, strict=True)) >= 4  # kick + 3


def _plain_bisection(s, fin_top, apex, fin_w, cell, xt, yt, radius, k_c, dt, fn_per_q):
    """Eq. (4) by the plain bisection (48 halvings, every step evaluated), in Python: the reference of
    :func:`impedance_envs.rcc.deburr._contact_kernel`."""
    def W(y, top):
        a = 0.0
        if y > top:
            a += fin_w * (min(y, apex) - top)
        if y > apex:
            a += (y - apex) * (y - apex)
        return a

    n = s.shape[0]
    i0, i1 = max(int(math.ceil((xt - radius) / cell)), 0), min(int(math.floor((xt + radius) / cell)), n - 1)
    cells, dmax = [], 0.0
    for j in range(i0, i1 + 1):
        dx = j * cell - xt
        q = radius * radius - dx * dx
        if q <= 0.0:
            continue
        y = yt - radius + math.sqrt(q)
        if y - s[j] > 0.0:
            cells.append((j, y))
            dmax = max(dmax, y - s[j])
    if not cells:
        return 0.0, 0.0
    if not math.isfinite(fn_per_q):
        return k_c * dmax, 0.0

    def area(e, commit=False):
        total = 0.0
        for j, y_env in cells:
            y = y_env - e
            if y > s[j]:
                total += W(y, fin_top[j]) - W(s[j], fin_top[j])
                if commit:
                    s[j] = y
        return total

    c_rhs = k_c * dt / fn_per_q
    lo, hi = 0.0, dmax
    for _ in range(48):
        e = 0.5 * (lo + hi)
        if area(e) * cell > c_rhs * e:
            lo = e
        else:
            hi = e
    return k_c * hi, area(hi, commit=True) * cell


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_removal_solve_equals_plain_bisection(seed):
    # every physics step of a pass (frame_skip = 1: one physics step per env step) re-solved from the profile
    # before it: the same force, removal and profile, bit for bit
    env = RccDeburrEnv(frame_skip=1)
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    pr, c = env.process, env.process._c
    solved = 0
    for _ in range(1600):
        s_before, omega = pr.s.copy(), pr.omega
        _, _, term, trunc, _ = env.step(rng.uniform(-1, 1, 3).astype(np.float32))
        if term or trunc:
            break
        if not 1e-3 < pr.tool[0] < 12e-3 or rng.uniform() > 0.25:  # on the part; a quarter of the steps
            continue
        fn_per_q = D.grinding_forces(c[D.C_U], 1.0, omega * c[D.C_R], c[D.C_KAPPA])[1] if omega > 0 else math.inf
        s_ref = s_before.copy()
        fn, vol = _plain_bisection(s_ref, pr.fin_top, c[D.C_APEX], c[D.C_WB], c[D.C_CELL], *pr.tool, c[D.C_R],
                                   c[D.C_KC], c[D.C_DT], fn_per_q)
        assert (fn, vol / c[D.C_DT]) == (pr.forces[1], pr.removal_rate)
        np.testing.assert_array_equal(s_ref, pr.s)
        solved += fn > 0.0
    assert solved > 100  # steps that cut
