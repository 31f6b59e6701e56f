"""Errors raised by the application layer; the CLI turns these into one line and an exit code."""

from __future__ import annotations


class MissionError(Exception):
    """Base class of every error raised in `mission` (backends included)."""


class UsageError(MissionError):
    """A command-line argument or config value is wrong; the message names it."""
