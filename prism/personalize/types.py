"""Shared data types of the personalization loop: reward candidates, checkpoints shown to people,
and the feedback they give back. Authors, feedback channels, the loop and the web console all speak
these types, so each of them can be replaced without touching the others."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol


@dataclass
class RewardCandidate:
    """One reward proposal: Python source defining ``compute_reward(state) -> (reward, components)``."""
    code: str
    author: str                      # "offline" | "openai" | ...
    rationale: str = ""              # the author's own short explanation
    unmapped: list[str] = field(default_factory=list)   # instruction phrases the author could not map


@dataclass
class AuthorRequest:
    """What a reward author is asked for in one iteration."""
    instruction: str
    num_candidates: int
    iteration: int
    reflection: str = ""             # automated feedback built from the last iteration's statistics
    human_feedback: str = ""         # the latest human prompt, if this iteration follows a checkpoint
    previous_best_code: str = ""     # the base's reward code: the best so far or a candidate carried forward
    errors: list[str] = field(default_factory=list)     # why the previous attempt's candidates failed
    feedback_history: list[str] = field(default_factory=list)  # every human prompt so far, oldest first
    intent: dict | None = None       # the current intent (prism.intent.Intent as a dict): what success means


@dataclass
class AuthorReply:
    candidates: list[RewardCandidate]
    prompt_tokens: int = 0
    completion_tokens: int = 0
    messages: list[dict] = field(default_factory=list)  # the chat messages sent (for persistence)
    raw_replies: list[str] = field(default_factory=list)
    dropped: list[str] = field(default_factory=list)    # why some replies yielded no candidate


class RewardAuthor(Protocol):
    name: str

    def propose(self, request: AuthorRequest) -> AuthorReply: ...


@dataclass
class Checkpoint:
    """What a person sees at a human-feedback checkpoint (also what the simulated user sees)."""
    cycle: int
    iteration: int
    instruction: str
    # one dict per finished iteration: {"iteration", "success", "place_success", "upright_success",
    #  "env_steps", "failure_modes": {name: rate}}
    metrics: list[dict]
    # reward component name -> values at ~10 training checkpoints of the current best candidate
    reward_curves: dict[str, list[float]]
    best_code: str
    videos: dict[str, str]           # "success" / "failure" -> path of an mp4 (relative to run dir), may be absent
    feedback_history: list[str]
    run_dir: str = ""
    best_code_path: str = ""         # the best reward code on disk (relative to run_dir)
    # the best policy's evaluation episodes, their last states (an .npz for prism.evaluate.load_final_states;
    # relative to run_dir): what a person watching its rollouts sees, measurable against any intent
    rollouts: str = ""
    intent_text: str = ""            # the loop's current intent in words (shown to people)


@dataclass
class Feedback:
    text: str = ""
    accept: bool = False             # True: stop the loop and keep the current best policy
    source: str = "human"            # "human" | "file" | "simulated" | "timeout"


class FeedbackChannel(Protocol):
    name: str

    def request(self, checkpoint: Checkpoint) -> Feedback: ...

    def progress(self, info: dict) -> None:
        """Live progress between checkpoints: {"stage", "iteration", "candidate", "env_steps", "eta_s", ...}."""

    def close(self) -> None: ...
