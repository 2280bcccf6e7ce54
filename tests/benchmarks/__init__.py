"""Tests of the scripts under benchmarks/ that compute rather than time (no timings are asserted)."""
