"""Fixtures of the CLI tests: a shared local Ray instance (skipped without the ray extra)."""

from __future__ import annotations

from tests.distributed.conftest import ray_instance

__all__ = ["ray_instance"]
