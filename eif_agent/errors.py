"""A small error hierarchy whose messages name the fix.

Programming mistakes (an unknown action name, a missing argument, a malformed
episode file) raise one of these. Ordinary action failures in an environment
(an object out of reach, a closed fridge) never raise: they come back in
``Observation.last_action_success`` / ``error_message``, as in AI2-THOR.
"""

from __future__ import annotations

from enum import Enum


class ErrorCode(str, Enum):
    INVALID_ACTION = "INVALID_ACTION"
    INVALID_ARGUMENT = "INVALID_ARGUMENT"
    MALFORMED_EPISODE = "MALFORMED_EPISODE"
    MISSING_DATA = "MISSING_DATA"
    INVALID_STATE = "INVALID_STATE"
    UNKNOWN_OBJECT_TYPE = "UNKNOWN_OBJECT_TYPE"
    MISSING_DEPENDENCY = "MISSING_DEPENDENCY"


class EifError(Exception):
    """Base class of every error this package raises on purpose."""

    code: ErrorCode = ErrorCode.INVALID_ARGUMENT

    def __init__(self, message: str, *, hint: str | None = None) -> None:
        self.message = message
        self.hint = hint
        text = f"[{self.code.value}] {message}"
        if hint:
            text += f"\n  hint: {hint}"
        text += f"\n  see: docs/troubleshooting.md#{self.code.value.lower().replace('_', '-')}"
        super().__init__(text)


class InvalidActionError(EifError, ValueError):
    """The action name is not one the environment knows (a programming error)."""

    code = ErrorCode.INVALID_ACTION


class InvalidArgumentError(EifError, ValueError):
    """An action or function got a missing, extra or ill-typed argument."""

    code = ErrorCode.INVALID_ARGUMENT


class MalformedEpisodeError(EifError, ValueError):
    """An episode record or file does not follow the benchmark format."""

    code = ErrorCode.MALFORMED_EPISODE


class MissingDataError(EifError, FileNotFoundError):
    """A data path (benchmark folder, asset database, checkpoint) is absent."""

    code = ErrorCode.MISSING_DATA


class MissingDependencyError(EifError, ImportError):
    """An optional package (an extra such as ``[clip]``) is not installed."""

    code = ErrorCode.MISSING_DEPENDENCY


class InvalidStateError(EifError, ValueError):
    """A saved environment state cannot be restored."""

    code = ErrorCode.INVALID_STATE


class UnknownObjectTypeError(EifError, KeyError):
    """An object type is not in the catalog."""

    code = ErrorCode.UNKNOWN_OBJECT_TYPE

    def __str__(self) -> str:  # KeyError would otherwise repr() the message
        return Exception.__str__(self)
