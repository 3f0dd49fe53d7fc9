"""The error hierarchy of walk2map.

Every error a user can meet subclasses :class:`W2MError` *and* the builtin it refines, so callers can
catch either ``W2MError`` (everything of ours) or the usual builtin (``ValueError``, ``FileNotFoundError``).
Messages say what was wrong and what to do about it.
"""

from __future__ import annotations


class W2MError(Exception):
    """Base class of every walk2map error."""


class InvalidInputError(W2MError, ValueError):
    """An input has the wrong shape, unit, order or value."""


class RecordingError(InvalidInputError):
    """A recording file cannot be read; the message names the file and the line."""


class RecordingNotFoundError(RecordingError, FileNotFoundError):
    """A recording file does not exist (catch it as ``RecordingError`` or ``FileNotFoundError``)."""


class PlanNotFoundError(InvalidInputError, FileNotFoundError):
    """A plan file does not exist (catch it as ``InvalidInputError`` or ``FileNotFoundError``)."""


class DataNotFoundError(InvalidInputError, FileNotFoundError):
    """A data folder or data file that a function needs is missing."""


class WalkTooLargeError(InvalidInputError):
    """A walk does not fit the floor-plan grid (it would be cropped)."""


class EmptyGeometryError(InvalidInputError):
    """A geometry that must not be empty (a footprint, a room) is empty."""


class ModelNotFoundError(W2MError, FileNotFoundError):
    """A learned model file is missing or does not match its model card."""


class StorageError(W2MError):
    """The database or the blob store failed."""


class StorageSettingsError(StorageError):
    """The settings name storage that is not there (a database in a missing folder); fix them, retrying cannot help."""


class DatabaseUnavailableError(StorageError, ConnectionError):
    """The plan database could not be reached, through every retry (the message names it, password hidden)."""


class ErasedDataError(W2MError, PermissionError):
    """The bytes or the contributor of an upload were erased on request (``w2m forget``); they are taken in no more."""
