#!/usr/bin/env bash
# Creates .venv and installs coopdrive with everything it needs (a fresh machine needs only
# Python >= 3.11 with pip and venv). torch is pinned to the CPU build that lies on disk
# here (2.13.0) and installed first, so no other torch is pulled in.
set -euo pipefail
cd "$(dirname "$0")"
PY=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
    "$PY" -m venv .venv
fi
.venv/bin/python -m pip install --quiet --upgrade pip
.venv/bin/python -m pip install --quiet "torch==2.13.0"
.venv/bin/python -m pip install --quiet -e ".[test,ray,benchmarks,onnx]"
echo "coopdrive installed in .venv: run .venv/bin/coopdrive --help"
