"""PRISM's error hierarchy.

A :class:`PrismError` means bad input or state that the message explains (a missing or corrupt file,
an option out of range, an endpoint that refused, a run directory from another version): the CLI
prints it as one line, ``prism: error: <message>``, and exits with status 2. Any other exception
escaping a command is a bug in PRISM and is printed with its traceback.

Each area has one class here; modules import it from here (and re-export it under their own module,
e.g. ``prism.il.dataset.DatasetError`` is :class:`DatasetError`). A class marked ``(ValueError)`` or
``(RuntimeError)`` below is also that built-in exception, so ``except ValueError`` catches it too.

::

    PrismError
    ├── ConfigError (ValueError)          an option or configuration value is invalid
    ├── DatasetError (RuntimeError)       a demonstration file is unusable
    ├── CheckpointError (RuntimeError)    a policy checkpoint cannot be used
    ├── TrainingError (RuntimeError)      imitation training cannot go on
    ├── RefineError (RuntimeError)        PPO refinement cannot go on
    ├── PersonalizeError (RuntimeError)   the personalization loop cannot go on
    ├── InstructionError (ValueError)     an instruction maps to no reward
    ├── LLMError (RuntimeError)           the LLM endpoint produced no reply
    ├── RewardError (RuntimeError)        reward code or a reward term failed
    ├── FeedbackError                     human feedback cannot be obtained or read
    ├── DeviceError (RuntimeError)        a teleoperation device or display is unavailable
    ├── RenderError (RuntimeError)        offscreen rendering is unavailable
    └── PipelineError (RuntimeError)      a run directory or stage cannot be used

Modules define narrower subclasses of these, e.g. ``prism.il.dataset.EmptySplitError`` (DatasetError),
``prism.personalize.prompts.NoCodeError`` (LLMError, ValueError),
``prism.personalize.feedback.FeedbackFileError`` (FeedbackError, ValueError) and the sandbox's
``RewardValidationError``, ``RewardTimeout`` and ``RewardCrash`` (RewardError).
"""
from __future__ import annotations

__all__ = ["PrismError", "ConfigError", "DatasetError", "CheckpointError", "TrainingError", "RefineError",
           "PersonalizeError", "InstructionError", "LLMError", "RewardError", "FeedbackError", "DeviceError",
           "RenderError", "PipelineError", "USER_ERRORS"]


class PrismError(Exception):
    """Bad input or state, explained in the message (printed without a traceback)."""


class ConfigError(PrismError, ValueError):
    """An option or configuration value is invalid (out of range, unknown name, contradictory)."""


class DatasetError(PrismError, RuntimeError):
    """A demonstration file is unusable; the message names the file (and demo / field).

    ``DatasetError(message)`` or ``DatasetError(path, message, demo=None, field=None)``; the second
    form builds the message ``dataset <path>, demo <demo>, field <field>: <message>`` and keeps
    ``path``, ``demo``, ``field`` and ``reason`` (the bare message) as attributes.
    """

    def __init__(self, path_or_message, message: str | None = None, demo: str | None = None,
                 field: str | None = None):
        if message is None:
            self.path, self.reason = None, str(path_or_message)
            self.demo, self.field = demo, field
            super().__init__(str(path_or_message))
            return
        self.path, self.demo, self.field, self.reason = str(path_or_message), demo, field, message
        where = f"dataset {path_or_message}"
        if demo is not None:
            where += f", demo {demo!r}"
        if field is not None:
            where += f", field {field!r}"
        super().__init__(f"{where}: {message}")


class CheckpointError(PrismError, RuntimeError):
    """A policy checkpoint could not be used; the message names the file and the problem."""


class TrainingError(PrismError, RuntimeError):
    """Training cannot continue (non-finite loss, incompatible resume, ...)."""


class RefineError(PrismError, RuntimeError):
    """Refinement cannot go on (bad input or numerical failure); the last good checkpoint is kept."""


class PersonalizeError(PrismError, RuntimeError):
    """The personalization loop cannot go on (bad start policy, incompatible resume, no valid candidate, ...)."""


class InstructionError(PrismError, ValueError):
    """The instruction is empty, maps to no known primitive, or contradicts itself."""


class LLMError(PrismError, RuntimeError):
    """The endpoint could not produce a reply (bad credentials, bad request, retries exhausted)."""

    def __init__(self, message: str, *, endpoint: str = "", status: int | None = None):
        super().__init__(message)
        self.endpoint = endpoint
        self.status = status


class RewardError(PrismError, RuntimeError):
    """Reward code failed (invalid source, failed to compile, raised, timed out) or a reward
    returned something unusable (wrong shape, NaN/inf)."""


class FeedbackError(PrismError):
    """Human feedback cannot be obtained or read (channel unavailable, feedback file invalid)."""


class DeviceError(PrismError, RuntimeError):
    """A device is unavailable (missing optional dependency, no hardware, no display)."""


class RenderError(PrismError, RuntimeError):
    """Offscreen rendering is unavailable or failed (no GL backend, bad camera)."""


class PipelineError(PrismError, RuntimeError):
    """A run directory or a stage's files cannot be used (missing, unreadable, another version)."""


# what the CLI reports as one line: PRISM's errors and problems with a path the user gave
USER_ERRORS: tuple[type[BaseException], ...] = (PrismError, FileNotFoundError, IsADirectoryError,
                                                NotADirectoryError, PermissionError)
