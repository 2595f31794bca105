#!/usr/bin/env bash
# Create (once) the project's virtual environment in .venv and install the project into it with
# the CPU build of torch. A virtual environment works on a stock Debian/Ubuntu python3, whose
# own pip refuses to install (PEP 668, "externally-managed-environment"); the Debian package that
# provides `venv` (python3-venv) comes from scripts/install-system-deps.sh.
# Usage: bash scripts/venv.sh [PIP TARGET, default "."]   (e.g. '.[test]')
# Interpreter: $PYTHON, else python3 on PATH.
set -euo pipefail
cd "$(dirname "$0")/.."
target="${1:-.}"
py="${PYTHON:-python3}"
if [ ! -x .venv/bin/python ]; then
  if ! "$py" -m venv .venv; then
    rm -rf .venv
    echo "error: '$py -m venv' failed; on Debian/Ubuntu install python3-venv" \
         "(bash scripts/install-system-deps.sh) and run this again" >&2
    exit 1
  fi
fi
# torch==2.13.0: on this project's machines a CPU build on local disk (see README)
.venv/bin/python -m pip install -q torch==2.13.0 -e "$target"
