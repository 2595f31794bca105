#!/usr/bin/env bash
# The README's test command: install the project with its test extras (CPU torch from this
# machine's disk), then run the suite offline.
set -euo pipefail
cd "$(dirname "$0")/.."
python3 -m pip install -q torch==2.13.0 -e '.[test]'
export HF_HUB_OFFLINE=1 TRANSFORMERS_OFFLINE=1 RERUN_ANALYTICS=false MUJOCO_GL=egl
rerun analytics disable >/dev/null 2>&1 || true
python3 -m pytest "$@"
