"""Benchmark scripts; run them as modules from the repository root.

``python -m benchmarks.protocol`` (``make bench`` runs them all).
"""
