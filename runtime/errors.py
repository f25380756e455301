"""The errors eclimb raises for bad input, and how a value is shown in their messages.

Every domain error is an :class:`EclimbError`, itself a ``ValueError`` (callers that
catch ``ValueError`` catch them all). Each message is one line naming the source, the
field, the value (:func:`show_value`) and what was expected.
"""

from __future__ import annotations

from typing import Any

__all__ = ["EclimbError", "MissionError", "OptionError", "SizingError", "TableError", "VehicleFileError", "show_value"]


class EclimbError(ValueError):
    """The base of eclimb's domain errors: an input (a file, a mission, a table, an
    option) that eclimb refuses, with a one-line message saying why."""


class OptionError(EclimbError):
    """An argument or option of a function or command that eclimb refuses (a value out of
    its range, an unknown choice, arrays of the wrong shape); the message names the
    argument, its value and what was expected."""


class VehicleFileError(EclimbError):
    """A vehicle file is malformed; the message names the file, field, value and expectation."""


class MissionError(EclimbError):
    """A mission is malformed; the message names the source, the key path, the value and the expectation."""


class TableError(EclimbError):
    """A file that is not a usable energy-state table."""


class SizingError(EclimbError):
    """A sizing file or a closure's input is unusable; the message names the field, value
    and expectation."""


def show_value(value: Any) -> str:
    """A value for a one-line error message: its repr, shortened, without numpy's type
    names (``nan``, not ``np.float64(nan)``)."""
    if hasattr(value, "item") and getattr(value, "ndim", None) == 0:
        value = value.item()
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."
