#!/usr/bin/env bash
# Creates .venv and installs skyduel with the extras its tests exercise (test, openspiel, ray, docs).
# Idempotent: safe to run again.
# torch==2.13.0 is installed first so a CPU machine gets the CPU wheel instead of a multi-GB CUDA
# build; the package's own range (torch>=2.13,<3) stays open for GPU users.
set -euo pipefail
cd "$(dirname "$0")/.."
python3 -m venv .venv
.venv/bin/python -m pip install -q --upgrade pip
.venv/bin/python -m pip install -q "torch==2.13.0"
.venv/bin/python -m pip install -q -e ".[test,openspiel,ray,docs]"
