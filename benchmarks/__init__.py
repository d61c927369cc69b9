"""Benchmark suite of sb3_hmcd: ``python -m benchmarks.run_all`` (``make bench``); see docs/performance.md."""
