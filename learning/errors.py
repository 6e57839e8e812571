"""The learning package's exceptions: one base, precise subclasses.

Every class derives from :class:`ValueError`, so the command line and the
web API treat them as bad input (``app`` maps them to exit code 2 or an HTTP
status in one place). Messages say what was wrong and what would be allowed.
"""

from __future__ import annotations

__all__ = [
    "InvalidConfig",
    "InvalidDemonstration",
    "InvalidFrame",
    "InvalidModel",
    "LearningError",
    "NotEnoughDemonstrations",
    "NotEnoughSamples",
]


class LearningError(ValueError):
    """Base class of every error raised by :mod:`learning`."""


class InvalidDemonstration(LearningError):
    """A demonstration's arrays are malformed: shapes, NaN/inf, non-increasing time."""


class NotEnoughDemonstrations(LearningError):
    """Fewer demonstrations than the method needs (at least 2)."""


class NotEnoughSamples(LearningError):
    """A demonstration, or the pooled data, has too few samples for the requested
    number of phases or Gaussian components."""


class InvalidConfig(LearningError):
    """A :class:`~learning.pipeline.LearnConfig` value (or a function argument
    such as a DTW band) is out of its allowed range; the message names the range."""


class InvalidModel(LearningError):
    """Arrays or metadata given to :meth:`LearnedModel.from_arrays` do not describe a model."""


class InvalidFrame(LearningError):
    """A task frame is malformed (shape, NaN/inf, not a proper rotation), or the
    frames given do not name the frames the model was taught with (the message
    lists them), or frames were given to a model learned without frames."""
