"""Candidate filters. Each returns a keep-mask (and the measured quantity);
the pipeline records which stage dropped each point."""

from vacfix.candidates.filters.continuity import filter_continuity
from vacfix.candidates.filters.inclination import filter_inclination
from vacfix.candidates.filters.seal import filter_seal, seal_disk_offsets, seal_ring_offsets
from vacfix.candidates.filters.support import filter_below_com, filter_visibility

__all__ = [
    "filter_below_com",
    "filter_continuity",
    "filter_inclination",
    "filter_seal",
    "filter_visibility",
    "seal_disk_offsets",
    "seal_ring_offsets",
]
