"""Reward terms in the style of IsaacLab's manager-based envs.

reward = sum_i weight_i * term_i(state); every term is a named pure function of the batched state
(``dict[str, np.ndarray]``, see :mod:`prism.tasks.state_api`) returning an array of shape (num_envs,).
Each weighted term is summed per episode and reported on its own when an episode ends. Generated
reward code (personalization) enters as one more term whose components are logged individually.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from prism.errors import RewardError

TermFn = Callable[[dict], np.ndarray]


@dataclass
class RewTerm:
    name: str
    func: TermFn
    weight: float = 1.0
    doc: str = ""
    # a term may return (values, components): its components are then logged as "<name>/<component>"
    has_components: bool = False


@dataclass
class RewardManager:
    num_envs: int
    terms: list[RewTerm] = field(default_factory=list)

    def __post_init__(self):
        names = [t.name for t in self.terms]
        dup = {n for n in names if names.count(n) > 1}
        if dup:
            raise ValueError(f"reward terms defined twice: {', '.join(sorted(dup))}")
        self._episode_sums: dict[str, np.ndarray] = {}
        self.last_values: dict[str, np.ndarray] = {}

    def add_term(self, name: str, func: TermFn, weight: float = 1.0, doc: str = "",
                 has_components: bool = False) -> None:
        if any(t.name == name for t in self.terms):
            raise ValueError(f"reward term '{name}' already exists; remove it first")
        self.terms.append(RewTerm(name, func, float(weight), doc, has_components))

    def remove_term(self, name: str) -> None:
        self.terms = [t for t in self.terms if t.name != name]
        self._episode_sums = {k: v for k, v in self._episode_sums.items()
                              if k != name and not k.startswith(name + "/")}

    def describe(self) -> str:
        """The active terms as text (what the reward author is told about r_base + r_aux)."""
        return "\n".join(f"- {t.name} (weight {t.weight:g}): {t.doc or 'no description'}" for t in self.terms)

    def compute(self, state: dict, rows: np.ndarray | None = None) -> np.ndarray:
        """The total reward of every env, or of the envs ``rows`` when ``state`` holds only theirs
        (their episode sums grow; the others' do not, and ``last_values`` is 0 for them)."""
        n = self.num_envs if rows is None else len(rows)
        total = np.zeros(n)
        values: dict[str, np.ndarray] = {}
        for t in self.terms:
            out = t.func(state)
            comps = {}
            if t.has_components:
                out, comps = out
            v = self._as_term_array(t.name, out, n, rows)
            weighted = t.weight * v
            values[t.name] = weighted
            for cname, cval in comps.items():
                values[f"{t.name}/{cname}"] = t.weight * self._as_term_array(f"{t.name}/{cname}", cval, n, rows)
            total += weighted
        if rows is None:
            for k, v in values.items():
                self._episode_sums[k] = self._episode_sums.get(k, np.zeros(self.num_envs)) + v
        else:
            for k, v in values.items():
                full = np.zeros(self.num_envs)
                full[rows] = v
                self._episode_sums[k] = self._episode_sums.get(k, np.zeros(self.num_envs)) + full
                values[k] = full
        self.last_values = values
        return total

    def _as_term_array(self, name: str, out, n: int, rows=None) -> np.ndarray:
        v = np.asarray(out, dtype=np.float64)
        if v.ndim == 0:
            v = np.full(n, float(v))
        if v.shape != (n,):
            raise RewardError(f"reward term '{name}' returned shape {v.shape}, expected ({n},)")
        if not np.all(np.isfinite(v)):
            bad = np.flatnonzero(~np.isfinite(v))
            raise RewardError(f"reward term '{name}' returned NaN or inf for envs "
                              f"{(bad if rows is None else rows[bad])[:8].tolist()}")
        return v

    def pop_episode_sums(self, env_ids: np.ndarray) -> dict[str, np.ndarray]:
        """Per-term episode sums of the envs that just finished; resets them to zero."""
        out = {}
        for k, v in self._episode_sums.items():
            out[k] = v[env_ids].copy()
            v[env_ids] = 0.0
        return out
