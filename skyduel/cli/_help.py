"""Help-text helpers shared by the verbs."""

from __future__ import annotations

__all__ = ["plain", "policy_option_help"]


def plain(docstring: str | None) -> str:
    """A module docstring as user-facing help: without the reStructuredText code markup."""
    return (docstring or "").replace("``", "")


def policy_option_help(role: str, drawn_per: str) -> str:
    """Help of a ``--pursuer``/``--evader`` option: the kinds of policy it names (a deployable agent draws
    one member per ``drawn_per``, e.g. "game" or "trial")."""
    return (f"policy name, path to a learned {role} (policy.pt or member folder) or a run's deployable agent "
            f"folder (RUN/agents/{role}: one member drawn per {drawn_per})")
