"""Experiments and benchmarks built on the whole system (the top layer)."""
