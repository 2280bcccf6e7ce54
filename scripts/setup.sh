#!/usr/bin/env bash
# Creates .venv and installs skyduel with the extras its tests exercise (test, openspiel, ray, docs).
# Idempotent: safe to run again.
# torch==2.13.0 is installed first, pinned, so that pip does not pick a newer (CUDA) release for the package's
# range (torch>=2.13,<3, open for GPU users). Which build the pin gets depends on the indexes pip reads: PyPI's
# Linux x86_64 wheel is the CUDA build, so on a CPU machine set TORCH_INDEX_URL to PyTorch's CPU index
# (https://download.pytorch.org/whl/cpu) to get the CPU wheel; machines that carry a local CPU wheel of
# 2.13.0 for pip (as this project's CI machines do) need nothing.
set -euo pipefail
cd "$(dirname "$0")/.."
python3 -m venv .venv
.venv/bin/python -m pip install -q --upgrade pip
.venv/bin/python -m pip install -q ${TORCH_INDEX_URL:+--index-url "$TORCH_INDEX_URL"} "torch==2.13.0"
.venv/bin/python -m pip install -q -e ".[test,openspiel,ray,docs]"
