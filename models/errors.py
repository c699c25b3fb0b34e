"""Errors raised by ``models``; each message says what was wrong and what would be valid."""

from __future__ import annotations


class ModelsError(Exception):
    """Base class for errors from the policy, dataset and training code."""


class ObservationKeyError(ModelsError, KeyError):
    """An observation key that the policy does not know."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0]) if self.args else ""


class DatasetError(ModelsError):
    """A dataset that cannot be trained on (no usable episodes, missing images, ...)."""


class CheckpointError(ModelsError):
    """A checkpoint file that is unreadable, corrupt or incompatible with this code."""


class ProfileError(ModelsError, KeyError):
    """An unknown training profile name."""

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else ""


class Cancelled(ModelsError):
    """Work stopped early because cancellation was requested."""


class TrainingCancelled(Cancelled):
    """Training stopped early (a resumable checkpoint was saved)."""


class EvaluationCancelled(Cancelled):
    """An evaluation stopped early (the rollout in progress was aborted, kept for review)."""
