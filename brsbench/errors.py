"""The project's error types, and the one shape of a message about bad input.

A user error (bad input, a failed simulation, a damaged dataset) is one of ``USER_ERRORS``: the
commands print its message on one line and exit 2. Anything else is a bug and keeps its
traceback (``brsbench.cli.command``).
"""

from __future__ import annotations

from typing import Any


class SimulationError(RuntimeError):
    """A case whose integration failed; the message names the case, its seed and parameters."""


class CorruptShardError(RuntimeError):
    """A shard is missing, truncated or corrupted; the message names it."""


class DatasetExistsError(ValueError):
    """The output directory holds a dataset made from another config."""


#: What a command reports in one line with exit status 2.
USER_ERRORS = (ValueError, FileNotFoundError, NotADirectoryError, PermissionError,
               SimulationError, CorruptShardError)


def invalid(key: str, value: Any, expected: str, fix: str) -> ValueError:
    """``<key> must be <expected>, got <value>; <fix>``: the message of every bad value."""
    return ValueError(f"{key} must be {expected}, got {value!r}; {fix}")
