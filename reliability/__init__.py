"""Randomised reliability campaigns (issue 8): fixed seeds, CI size and full size.

Run ``python -m reliability.report`` (full size) or ``python -m reliability.report --size
ci`` to regenerate ``docs/reliability.md``; ``tests/test_reliability.py`` runs the CI size.
"""
