#!/usr/bin/env bash
# Regenerates the lock of the test command's tools and test dependencies
# (requirements/test-py<MAJOR><MINOR>.txt) from the extras in pyproject.toml and
# requirements/tools.in, resolved for today's newest versions. A deliberate step: commit the
# new lock together with whatever the new versions ask of the code, after
# `bash scripts/check.sh` passes on it (CONTRIBUTING.md, The test lock).
#
#   bash scripts/lock.sh          # for Python 3.11, the version CI runs
#   bash scripts/lock.sh 3.12     # a lock for another Python version
set -euo pipefail
cd "$(dirname "$0")/.."
py="${1:-3.11}"
out="requirements/test-py${py/./}.txt"
# The resolver itself is pinned, so the same day and the same inputs give the same file.
uv_version="0.13.15"
tools="$(mktemp -d)"
trap 'rm -rf "$tools"' EXIT
python3 -m venv "$tools/venv"
"$tools/venv/bin/python" -m pip install --quiet "uv==$uv_version"
"$tools/venv/bin/uv" pip compile pyproject.toml requirements/tools.in \
    --extra test --extra rl --extra ray --extra plot --extra progress --extra docs \
    --python-version "$py" --python-platform x86_64-manylinux_2_28 \
    --custom-compile-command "bash scripts/lock.sh${1:+ $1}" \
    --quiet -o "$out"
echo "wrote $out"
