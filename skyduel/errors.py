"""Error types a user can cause; the CLI prints their message without a traceback."""

from __future__ import annotations

__all__ = ["ConfigError", "SkyduelError", "UnknownNameError"]


class SkyduelError(Exception):
    """Base class of the errors that skyduel raises for bad user input."""


class ConfigError(SkyduelError, ValueError):
    """A configuration value or key is wrong; the message names its dotted path.

    ``ConfigError.at(key, problem)`` builds the one message style, ``"<key>: <problem>"``, and remembers
    ``key`` (relative to the config that raised it) so that a loader can prefix the full dotted path.
    """

    key: str | None = None
    """The key the problem is about, relative to the config that raised it (None: not recorded)."""
    problem: str = ""
    """The message without the key."""

    @classmethod
    def at(cls, key: str, problem: str, label: str = "") -> ConfigError:
        """Return ``ConfigError("<label><key>: <problem>")`` that records ``key`` and ``problem``."""
        error = cls(f"{label}{key}: {problem}")
        error.key, error.problem = key, problem
        return error


class UnknownNameError(SkyduelError, KeyError):
    """A registry lookup failed; the message lists the known names."""

    def __str__(self) -> str:
        """Return the message without KeyError's quoting."""
        return str(self.args[0]) if self.args else ""
