"""eclimb: energy-state ascent guidance, precomputed as tables and flown fast."""

__version__ = "0.1.0"
