"""The one error type of the harness: a problem of the user's input, reported as one line."""

from __future__ import annotations


class HarnessError(Exception):
    """A user-facing problem (unknown policy, bad scenario, bad threshold)."""
