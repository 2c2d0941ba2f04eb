"""The exceptions the sandbox raises; every one is a :class:`RewardError`."""
from __future__ import annotations

from prism.errors import RewardError

__all__ = ["RewardError", "RewardValidationError", "RewardTimeout", "RewardCrash"]


class RewardValidationError(RewardError):
    """The source was rejected by :func:`~prism.personalize.sandbox.validate_source`; ``errors`` lists every reason."""

    def __init__(self, errors: list[str]):
        self.errors = list(errors)
        super().__init__("reward code rejected: " + "; ".join(self.errors))


class RewardTimeout(RewardError):
    """A call to the reward code ran past its wall-clock limit (the worker was killed)."""


class RewardCrash(RewardError):
    """The sandbox worker process died (e.g. killed by a signal) or did not start."""
