"""Side-by-side benchmarks (issue 9). ``python -m benchmarks.run`` regenerates docs/performance.md."""
