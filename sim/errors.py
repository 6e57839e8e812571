"""The simulation package's exceptions: one base, precise subclasses.

All derive from ``ValueError`` so that callers may treat them as bad input;
``app`` maps them to HTTP status codes in one place.
"""

from __future__ import annotations


class SimError(ValueError):
    """Base class of every error raised by :mod:`sim`."""


class InvalidParameter(SimError):
    """A parameter is out of its allowed range; the message names the range."""


class InvalidDemonstration(SimError):
    """Demonstration arrays are malformed (shapes, NaN, non-increasing time)."""


class RecorderError(SimError):
    """The recorder was used out of order (stop without start, start twice)."""


class UnsafeReference(SimError):
    """The dry run refused a reference trajectory; the message says why."""
