"""Errors of the STS pipeline; messages say what was wrong and what would be valid."""

from __future__ import annotations


class StsError(ValueError):
    """Base class of STS processing errors (a ValueError: bad input, not a bug)."""


class FrameFormatError(StsError):
    """A frame that the configured sensor cannot read (size, channels, dtype)."""


class TooFewMarkersError(StsError):
    """A reference frame with too few markers, or markers that do not form a grid.

    ``found`` and ``needed`` are marker counts; ``regularity`` the fraction of
    markers whose nearest-neighbour distance is within 25 % of the median.
    """

    def __init__(self, message: str, *, found: int, needed: int, regularity: float = 1.0):
        super().__init__(message)
        self.found = found
        self.needed = needed
        self.regularity = regularity
