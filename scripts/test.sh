#!/usr/bin/env bash
# Set up (scripts/setup.sh) and run the default test suite; exit non-zero on any failure,
# including pytest's exit code 5 when no test was collected.
set -uo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh || exit 1
export MUJOCO_GL="${MUJOCO_GL:-egl}"
.venv/bin/python -m pytest -q -m "not slow" "$@"
rc=$?
if [ "$rc" -eq 5 ]; then echo "no tests were collected: failing" >&2; exit 1; fi
exit "$rc"
