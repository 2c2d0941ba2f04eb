"""A synthetic operator: a scripted demonstrator that behaves like a non-expert person.

It wraps :class:`prism.tasks.experts.ScriptedExpert` and, per episode and per env, samples

* the expert's knobs (:class:`ExpertParams`): speed, approach height, grasp offset in the cube frame,
  carry height, toss release distance / swing speed / lateral swing offset -- so paths, grasps and
  toss timings differ between demos (multi-modal data);
* smooth action noise: an Ornstein-Uhlenbeck process on the six pose deltas;
* hesitation: occasional pauses (the arm stops for a few steps) and small corrections (a short drift
  in a random direction that the expert then corrects);
* occasional operator faults that usually make the attempt fail (they are labelled by the task's
  success predicate, like every demo): ``early_release`` (opens the gripper while carrying),
  ``sloppy_grasp`` (a large grasp offset), ``weak_toss`` (PickToss: a slow, short swing).

Everything scales with ``skill`` in [0, 1] (1 = nearly the expert, 0 = clumsy); the default gives
roughly 80 % success on PickToss. Randomness comes from ``seed`` only, so a run is reproducible.
"""
from __future__ import annotations

import json

import numpy as np

from prism.errors import ConfigError
from prism.tasks.experts import DESCEND, DONE, FINAL, GRASP, LIFT, REACH, TRANSPORT, ExpertParams, ScriptedExpert

DEFAULT_SKILL = 0.7
FAULTS = ("none", "early_release", "sloppy_grasp", "weak_toss")
PARAM_NAMES = ("speed", "approach_height", "grasp_offset_x", "grasp_offset_y", "carry_height", "release_dist",
               "toss_speed", "lateral", "via_height")


class SyntheticOperator:
    """Call ``reset(rows)`` at the start of each env's episode and ``act(state)`` every step."""

    def __init__(self, task: str, num_envs: int, skill: float = DEFAULT_SKILL, seed: int = 0):
        if not 0.0 <= float(skill) <= 1.0:
            raise ConfigError(f"skill must be in [0, 1], got {skill}")
        self.task = getattr(task, "name", task)
        self.n = int(num_envs)
        self.skill = float(skill)
        self.rng = np.random.default_rng(seed)
        n = self.n
        self.params = ExpertParams(**{k: np.zeros(n) for k in PARAM_NAMES})
        self._defaults()
        self.expert = ScriptedExpert(self.task, n, self.params)
        self.ou = np.zeros((n, 6))
        self.pause_left = np.zeros(n, np.int64)
        self.drift_left = np.zeros(n, np.int64)
        self.drift = np.zeros((n, 3))
        self.fault = np.zeros(n, np.int64)
        self.fault_armed = np.zeros(n, bool)
        self.fault_step = np.zeros(n, np.int64)
        self.released = np.zeros(n, bool)
        self.t = np.zeros(n, np.int64)
        self.num_pauses = np.zeros(n, np.int64)
        self.num_corrections = np.zeros(n, np.int64)
        self.reset()

    def _defaults(self):
        d = ExpertParams()
        for k in PARAM_NAMES:
            getattr(self.params, k)[:] = getattr(d, k)

    @property
    def phase(self) -> np.ndarray:
        return self.expert.phase

    # ----------------------------------------------------------------------------------- sampling
    def reset(self, rows=None) -> None:
        rows = np.arange(self.n) if rows is None else np.asarray(rows, np.int64)
        k = len(rows)
        if k == 0:
            return
        r, u = self.rng, 1.0 - self.skill          # u: sloppiness
        p = self.params
        p.speed[rows] = r.uniform(0.45, 0.75, k) + 0.25 * self.skill
        p.approach_height[rows] = r.uniform(0.05, 0.14, k)
        off = 0.003 + 0.007 * u
        p.grasp_offset_x[rows] = np.clip(r.normal(0.0, off, k), -0.015, 0.015)
        p.grasp_offset_y[rows] = np.clip(r.normal(0.0, off, k), -0.015, 0.015)
        p.carry_height[rows] = r.uniform(0.11, 0.17, k)   # > ~0.18 m makes weak tosses
        p.release_dist[rows] = np.clip(r.normal(0.07, 0.008 + 0.012 * u, k), 0.03, 0.11)
        p.toss_speed[rows] = r.uniform(0.5, 0.8, k)
        # the expert's swing start leaves the workspace (x < 0.15 m) for lateral > 0: sample one side
        p.lateral[rows] = r.uniform(-0.08, 0.0, k)
        p.via_height[rows] = r.uniform(0.0, 0.05, k)
        # faults: probability grows with sloppiness
        p_fault = 0.02 + 0.30 * u
        fault = np.where(r.random(k) < p_fault, r.integers(1, len(FAULTS), k), 0)
        if self.task != "PickToss":
            fault = np.where(fault == FAULTS.index("weak_toss"), FAULTS.index("early_release"), fault)
        self.fault[rows] = fault
        sloppy = rows[fault == FAULTS.index("sloppy_grasp")]
        if len(sloppy):
            ang = r.uniform(0, 2 * np.pi, len(sloppy))
            mag = r.uniform(0.018, 0.026, len(sloppy))
            p.grasp_offset_x[sloppy] = mag * np.cos(ang)
            p.grasp_offset_y[sloppy] = mag * np.sin(ang)
        weak = rows[fault == FAULTS.index("weak_toss")]
        if len(weak):
            p.toss_speed[weak] = r.uniform(0.12, 0.2, len(weak))
            p.release_dist[weak] = r.uniform(0.18, 0.24, len(weak))
        self.fault_armed[rows] = fault == FAULTS.index("early_release")
        self.fault_step[rows] = r.integers(1, 8, k)     # steps into the transport before letting go
        self.released[rows] = False
        self.ou[rows] = 0.0
        self.pause_left[rows] = 0
        self.drift_left[rows] = 0
        self.t[rows] = 0
        self.num_pauses[rows] = 0
        self.num_corrections[rows] = 0
        self.expert.reset(rows)

    def episode_info(self, i: int) -> dict:
        """What was sampled for env i's current episode (stored as demo attributes)."""
        return {"operator_params": json.dumps({k: round(float(getattr(self.params, k)[i]), 5) for k in PARAM_NAMES}),
                "operator_fault": FAULTS[int(self.fault[i])], "operator_skill": self.skill,
                "operator_pauses": int(self.num_pauses[i]), "operator_corrections": int(self.num_corrections[i])}

    # ----------------------------------------------------------------------------------- acting
    def act(self, state: dict) -> np.ndarray:
        n, r, u = self.n, self.rng, 1.0 - self.skill
        a = self.expert.act(state)
        ph = self.expert.phase
        # smooth (OU) noise on the pose deltas
        theta = 0.25
        sig = np.r_[np.full(3, 0.04 + 0.14 * u), np.full(3, 0.015 + 0.05 * u)]
        self.ou += -theta * self.ou + sig * r.standard_normal((n, 6))
        free = (ph == REACH) | (ph == TRANSPORT) | (ph == LIFT)
        careful = (ph == DESCEND) | (ph == GRASP)
        scale = np.where(careful, 0.35, 1.0)[:, None]
        a[:, :6] += self.ou * scale
        # hesitation: start pauses / corrections only in free-space phases
        p_pause = 0.01 + 0.05 * u
        p_corr = 0.01 + 0.05 * u
        idle = free & (self.pause_left == 0) & (self.drift_left == 0)
        start_pause = idle & (r.random(n) < p_pause)
        self.pause_left[start_pause] = r.integers(2, 7, int(start_pause.sum()))
        self.num_pauses += start_pause
        start_corr = idle & ~start_pause & (r.random(n) < p_corr)
        k = int(start_corr.sum())
        if k:
            d = r.standard_normal((k, 3))
            d[:, 2] *= 0.3
            d /= np.linalg.norm(d, axis=1, keepdims=True)
            self.drift[start_corr] = d * r.uniform(0.15, 0.35, (k, 1))
            self.drift_left[start_corr] = r.integers(2, 5, k)
            self.num_corrections += start_corr
        pausing = self.pause_left > 0
        a[pausing, :6] *= 0.05
        self.pause_left[pausing] -= 1
        drifting = (self.drift_left > 0) & ~pausing
        a[drifting, :3] += self.drift[drifting]
        self.drift_left[drifting] -= 1
        # faults
        carrying = (ph == TRANSPORT) | (ph == FINAL)
        counting = self.fault_armed & carrying
        self.fault_step[counting] -= 1
        trigger = counting & (self.fault_step <= 0)
        self.released |= trigger
        self.fault_armed &= ~trigger
        a[self.released, 6] = -1.0
        done = ph == DONE
        a[done, :6] *= 0.3
        self.t += 1
        return np.clip(a, -1.0, 1.0)


__all__ = ["SyntheticOperator", "DEFAULT_SKILL", "FAULTS"]
