"""Help-text helpers shared by the verbs."""

from __future__ import annotations

__all__ = ["plain"]


def plain(docstring: str | None) -> str:
    """A module docstring as user-facing help: without the reStructuredText code markup."""
    return (docstring or "").replace("``", "")
