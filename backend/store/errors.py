"""Errors raised by the episode store.

The HTTP layer maps them by class: :class:`NotFound` -> 404,
:class:`InvalidValue` -> 422, :class:`Conflict` -> 409 (:class:`EpisodePurged` ->
410). Every message names what was wrong and, where there is a short list, what would
be valid.
"""

from __future__ import annotations

from collections.abc import Iterable


class StoreError(Exception):
    """Base class of everything the store raises on purpose."""


class NotFound(StoreError, LookupError):
    """An id or name does not exist in the store."""

    def __init__(self, what: str, key: object) -> None:
        self.what = what
        self.key = key
        super().__init__(f"{what} {key!r} not found")


class InvalidValue(StoreError, ValueError):
    """A value given to the store is not allowed; the message says what is."""

    def __init__(self, field: str, message: str) -> None:
        self.field = field
        super().__init__(f"{field}: {message}")

    @classmethod
    def choice(cls, field: str, value: object, valid: Iterable[object]) -> InvalidValue:
        shown = ", ".join(repr(v) for v in valid)
        return cls(field, f"{value!r} is not valid; valid values: {shown}")


class Conflict(StoreError):
    """The request is well formed but the record is in the wrong state for it."""


class EpisodeClosed(Conflict):
    """Steps or recording fields were sent to an episode that is no longer recording."""

    def __init__(self, episode_id: int, status: str) -> None:
        self.episode_id = episode_id
        self.status = status
        super().__init__(
            f"episode {episode_id} is {status}, not recording; committed episodes never change "
            "(only labels, notes, the review flag and soft delete)"
        )


class EpisodePurged(Conflict):
    """The steps or frames of a purged episode were asked for (HTTP 410): they are gone;
    the episode's row (labels, lineage) is all that is left."""

    def __init__(self, episode_id: int, purged_at: str) -> None:
        self.episode_id = episode_id
        self.purged_at = purged_at
        super().__init__(
            f"episode {episode_id} was purged on {purged_at}: its steps and frames were "
            "removed; only its row (labels, lineage) is left"
        )


class SchemaError(StoreError):
    """The database file's schema cannot be used by this version of the studio."""


class SchemaTooNew(SchemaError):
    """The file was written by a newer studio; we refuse to touch it."""

    def __init__(self, path: object, found: int, supported: int) -> None:
        self.found = found
        self.supported = supported
        super().__init__(
            f"store {path} has schema version {found}, newer than this studio supports "
            f"({supported}); upgrade sts-studio or use another data folder (--data)"
        )


class StoreBusy(StoreError):
    """Another connection held the write lock for longer than the busy timeout (HTTP 503)."""


class StoreFull(StoreError):
    """The disk (or file system) holding the store is full: the write was rolled back
    (HTTP 507). Nothing committed is lost; a recording in progress is aborted."""

    def __init__(self, path: object) -> None:
        super().__init__(
            f"the disk holding the store {path} is full, so nothing more can be written: "
            "free space there (sts-studio store info shows what the data folder holds; "
            "sts-studio store purge removes deleted episodes) and try again"
        )


class StoreClosed(StoreError):
    """The store was used after :meth:`Store.close`."""


class NoActiveCalibration(NotFound):
    """Force matching (or ``GET /calibrations/active``) needs an active calibration and
    none is active. The one refusal every surface (CLI, HTTP, UI) gives."""

    def __init__(self) -> None:
        self.what, self.key = "calibration", "active"
        StoreError.__init__(
            self,
            "no calibration is active; force matching needs one: run a calibration and "
            "accept it (sts-studio calibrate, the rig program 'calibrate' or the Calibrate "
            "tab), or activate a stored one (POST /calibrations/{id}/activate); or replay "
            "without force matching",
        )


class DatasetNotFound(NotFound):
    """No dataset has this name; the message lists the names there are."""

    def __init__(self, name: object, known: Iterable[str]) -> None:
        self.what, self.key = "dataset", name
        names = list(known)
        StoreError.__init__(
            self,
            f"dataset {name!r} not found; known datasets: "
            + (", ".join(names) if names else "none yet (collect demos, or save a Review search)"),
        )


class ModelNotFound(NotFound):
    """No registered model has this id; the message lists the ids there are."""

    def __init__(self, model_id: object, known: Iterable[int]) -> None:
        self.what, self.key = "model", model_id
        ids = list(known)
        StoreError.__init__(
            self,
            f"no model {model_id!r} in the store; known model ids: "
            + (str(ids) if ids else "none yet (train one)"),
        )
