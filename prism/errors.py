"""The error types that mean "bad input or state, explained in the message" (printed without a traceback)."""
from __future__ import annotations


def _collect() -> tuple[type, ...]:
    errs: list[type] = [FileNotFoundError, ValueError]
    for mod, names in (
        ("prism.il.dataset", ("DatasetError",)),
        ("prism.il.train", ("TrainingError",)),
        ("prism.policies.gmm_rnn", ("CheckpointError",)),
        ("prism.rl.ppo", ("RefineError",)),
        ("prism.personalize.loop", ("PersonalizeError",)),
        ("prism.personalize.offline_author", ("InstructionError",)),
        ("prism.personalize.llm_author", ("LLMError",)),
        ("prism.personalize.prompts", ("NoCodeError",)),
        ("prism.demos.dataset_io", ("DatasetError",)),
        ("prism.demos.devices", ("DeviceError",)),
        ("prism.personalize.feedback", ("FeedbackChannelError", "FeedbackFileError")),
        ("prism.personalize.sandbox", ("RewardError",)),
        ("prism.pipeline", ("PipelineError",)),
        ("prism.sim.render", ("RenderError",)),
    ):
        try:
            m = __import__(mod, fromlist=list(names))
        except Exception:
            continue
        errs += [getattr(m, n) for n in names if hasattr(m, n)]
    return tuple(errs)


USER_ERRORS = _collect()
