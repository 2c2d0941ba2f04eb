"""A simulated user for benchmarks and for running the personalization loop unattended.

**This is not a person.**  It stands in for one in benchmarks (and in the offline default), so runs
are reproducible: a hidden *intent* (what the person really wants, e.g. ``max_tilt_deg=10``) and a
seed determine every word it writes.  Like a real user it sees only what a
:class:`~prism.personalize.types.Checkpoint` shows -- the per-iteration metrics (``success``,
``place_success``, ``upright_success``, ``failure_modes`` rates), the reward curves and the best
reward code -- never the simulator state or the policy.

At each checkpoint it looks at the best iteration so far (the policy the loop keeps) and either

* **accepts** when ``success >= intent["accept_success"]`` (and, when given,
  ``place_success >= intent["min_place_success"]`` / ``upright_success >=
  intent["min_upright_success"]``), or when ``checkpoint.cycle >= intent["max_cycles"]``; or
* writes one or two sentences about what is **most wrong**: the failure mode with the highest
  rate (times ``intent["importance"][category]``, default 1), e.g. *"The cube keeps tipping over
  while you carry it, keep it upright, within 10 degrees."*, *"It still tosses the cube; put it down
  gently on the mark."*, *"Close, but it stops a few centimetres off the mark; place it more
  precisely."*  Numbers come from the intent.  When its previous feedback (the last entry of
  ``checkpoint.feedback_history``) was about the same problem it insists (*"much"*, *"still"*).

With ``noise > 0`` it sometimes writes something vague instead (a realistic, unhelpful user).  The
sentences use the vocabulary of :mod:`prism.personalize.offline_author`, which maps all of them.
"""
from __future__ import annotations

from prism.errors import ConfigError

import random
from dataclasses import dataclass, field
from typing import Any

from prism.personalize.types import Checkpoint, Feedback

__all__ = ["SimulatedUser", "DEFAULT_INTENT", "CATEGORIES", "failure_category"]

DEFAULT_INTENT: dict[str, Any] = {
    # accept once the best iteration's success rate reaches this: a demanding user, at the paper's
    # final level (96.8 %), so a checkpoint at 80 % asks for more instead of ending the loop there
    "accept_success": 0.97,
    "min_place_success": None,      # optional extra acceptance thresholds
    "min_upright_success": None,
    "place_tolerance_m": 0.03,      # what the person means by "on the mark"
    "max_tilt_deg": 15.0,           # how upright the person wants the cube
    "max_cycles": None,             # accept whatever there is at this checkpoint (patience)
    "importance": {},               # category -> factor on its failure rate when picking what to say
}

# failure-mode name keywords -> category (order = priority when rates tie)
CATEGORIES: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("toss", ("toss", "throw", "fling", "cupboard")),
    ("tilt", ("tilt", "tip", "toppl", "upright", "knock")),
    ("drop", ("drop", "fell", "fall", "off_table")),
    ("off_target", ("off_target", "miss", "far", "target", "place")),
    ("no_grasp", ("grasp", "pick", "reach")),
    ("timeout", ("timeout", "time", "held", "release")),
)
_PRIORITY = [c for c, _ in CATEGORIES]

_TEMPLATES: dict[str, tuple[str, ...]] = {
    "tilt": (
        "The cube keeps tipping over while you carry it, keep it upright, within {tilt} degrees.",
        "It tilts the cube too much; don't let it tip over, stay within {tilt} degrees.",
        "Keep the cube vertical the whole time, it still leans more than {tilt} degrees.",
    ),
    "toss": (
        "It still tosses the cube; put it down gently on the mark.",
        "Stop throwing the cube, set it down on the target instead.",
        "Don't toss it into the cupboard, place it gently on the marked spot.",
    ),
    "drop": (
        "It lets the cube drop onto the table; lower it gently onto the mark.",
        "Don't drop the cube, release it gently on the target.",
    ),
    "off_target": (
        "Close, but it stops a few centimetres off the mark; place it more precisely, within {tol} cm.",
        "It misses the target; put it closer to the mark, within {tol} cm.",
        "The cube ends up next to the pad, place it more precisely on the marked spot.",
    ),
    "no_grasp": (
        "It doesn't even pick the cube up; grasp it firmly first.",
        "The robot fails to grab the cube, pick it up first.",
    ),
    "timeout": (
        "It never finishes: put the cube down on the mark and let go of it.",
        "It takes too long and never lets go of the cube, release it on the target.",
    ),
}
_INSIST: dict[str, str] = {
    "tilt": "Still tipping over. Be much gentler with it.",
    "toss": "Still tossing it. Be much gentler when you let go.",
    "drop": "It still drops it. Be much gentler when you let go.",
    "off_target": "Still not on the mark. Much more precisely, please.",
    "no_grasp": "It still does not grasp the cube.",
    "timeout": "It still takes too long.",
}
_VAGUE = ("Hmm, not quite what I wanted.", "Try again, that is not it.", "No, not like that.")
_ACCEPT = "Looks good, accept."
_PATIENCE = "Good enough for now, accept."

# words in a feedback text that tell which category it was about (the user's own previous words)
_TEXT_CUES: dict[str, tuple[str, ...]] = {
    "tilt": ("tip", "tilt", "upright", "vertical", "lean"),
    "toss": ("toss", "throw"),
    "drop": ("drop",),
    "off_target": ("off the mark", "misses", "precise", "next to the pad", "closer", "not on the mark"),
    "no_grasp": ("pick the cube up", "grab", "grasp"),
    "timeout": ("too long", "never finishes", "never lets go"),
}


def failure_category(name: str) -> str | None:
    """The category of a failure-mode name (``tilted`` -> ``tilt``), None when unknown."""
    n = name.lower()
    for cat, keys in CATEGORIES:
        if any(k in n for k in keys):
            return cat
    return None


def _rate(v: Any) -> float:
    try:
        f = float(v)
    except (TypeError, ValueError):
        return 0.0
    return f if f == f else 0.0        # NaN -> 0


@dataclass
class SimulatedUser:
    """A deterministic simulated person with a hidden intent (see the module docstring)."""
    intent: dict[str, Any] = field(default_factory=dict)
    seed: int = 0
    noise: float = 0.0              # probability of a vague, unhelpful answer
    name: str = "simulated-user"

    def __post_init__(self):
        unknown = set(self.intent) - set(DEFAULT_INTENT)
        if unknown:
            raise ConfigError(f"unknown intent keys {sorted(unknown)}; known: {sorted(DEFAULT_INTENT)}")
        merged = dict(DEFAULT_INTENT)
        merged.update(self.intent)
        self.intent = merged
        if not 0.0 <= float(self.noise) <= 1.0:
            raise ConfigError(f"noise must be in [0, 1], got {self.noise}")

    # -- what it sees ------------------------------------------------------------------------
    @staticmethod
    def best_metrics(checkpoint: Checkpoint) -> dict | None:
        """The iteration with the highest success rate (the latest among equals); None when none."""
        ms = [m for m in (checkpoint.metrics or []) if isinstance(m, dict)]
        if not ms:
            return None
        best = ms[0]
        for m in ms[1:]:
            if _rate(m.get("success")) >= _rate(best.get("success")):
                best = m
        return best

    def satisfied(self, m: dict) -> bool:
        it = self.intent
        if _rate(m.get("success")) < float(it["accept_success"]):
            return False
        if it["min_place_success"] is not None and _rate(m.get("place_success")) < float(it["min_place_success"]):
            return False
        if it["min_upright_success"] is not None and \
                _rate(m.get("upright_success")) < float(it["min_upright_success"]):
            return False
        return True

    def judge(self, checkpoint: Checkpoint) -> dict:
        """{"accept": bool, "category": str | None, "rate": float, "reason": str} for a checkpoint."""
        m = self.best_metrics(checkpoint)
        if m is None:
            return {"accept": False, "category": None, "rate": 0.0, "reason": "no metrics yet"}
        if self.satisfied(m):
            return {"accept": True, "category": None, "rate": 0.0, "reason": "metrics meet the intent"}
        mc = self.intent["max_cycles"]
        if mc is not None and checkpoint.cycle >= int(mc):
            return {"accept": True, "category": None, "rate": 0.0, "reason": "out of patience"}
        importance = self.intent.get("importance") or {}
        scores: dict[str, float] = {}
        for mode, rate in (m.get("failure_modes") or {}).items():
            cat = failure_category(str(mode))
            if cat is None:
                continue
            scores[cat] = max(scores.get(cat, 0.0), _rate(rate) * float(importance.get(cat, 1.0)))
        if scores and max(scores.values()) > 0.0:
            top = max(scores.values())
            cat = min((c for c, s in scores.items() if s == top), key=_PRIORITY.index)
            return {"accept": False, "category": cat, "rate": top, "reason": f"most frequent failure: {cat}"}
        place, upright = _rate(m.get("place_success")), _rate(m.get("upright_success"))
        cat = "tilt" if upright < place else "off_target"
        return {"accept": False, "category": cat, "rate": 1.0 - min(place, upright),
                "reason": "no failure modes reported; lower of place/upright success"}

    # -- what it says ------------------------------------------------------------------------
    def feedback(self, checkpoint: Checkpoint) -> Feedback:
        verdict = self.judge(checkpoint)
        if verdict["accept"]:
            text = _ACCEPT if verdict["reason"] == "metrics meet the intent" else _PATIENCE
            return Feedback(text=text, accept=True, source="simulated")
        cat = verdict["category"]
        if cat is None:
            return Feedback(text="", accept=False, source="simulated")
        rng = random.Random(f"{self.seed}:{checkpoint.cycle}:{cat}")
        if self.noise > 0.0 and rng.random() < self.noise:
            return Feedback(text=rng.choice(_VAGUE), accept=False, source="simulated")
        tilt = float(self.intent["max_tilt_deg"])
        tol_cm = float(self.intent["place_tolerance_m"]) * 100.0
        text = rng.choice(_TEMPLATES[cat]).format(tilt=f"{tilt:g}", tol=f"{tol_cm:g}")
        last = (checkpoint.feedback_history or [""])[-1] or ""
        if self._category_of_text(last) == cat:
            text = f"{text} {_INSIST[cat]}"
        return Feedback(text=text, accept=False, source="simulated")

    __call__ = feedback

    @staticmethod
    def _category_of_text(text: str) -> str | None:
        t = text.lower()
        for cat in _PRIORITY:
            if any(cue in t for cue in _TEXT_CUES[cat]):
                return cat
        return None
