"""Error types a user can cause; the CLI prints their message without a traceback."""

from __future__ import annotations

__all__ = ["ConfigError", "SkyduelError", "UnknownNameError"]


class SkyduelError(Exception):
    """Base class of the errors that skyduel raises for bad user input."""


class ConfigError(SkyduelError, ValueError):
    """A configuration value or key is wrong; the message names its dotted path."""


class UnknownNameError(SkyduelError, KeyError):
    """A registry lookup failed; the message lists the known names."""

    def __str__(self) -> str:
        """Return the message without KeyError's quoting."""
        return str(self.args[0]) if self.args else ""
