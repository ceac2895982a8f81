#!/usr/bin/env bash
# Every test of the project: Rust formatting, lints and tests, the Python package built
# and installed with its test extra, Python lint, format and types, pytest, the stub
# check, and a scoring gate.
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TERM_COLOR=never
python3 -m pip install --quiet --upgrade pip >/dev/null 2>&1 || true
python3 -m pip install --quiet ".[test]"
cargo fmt --all -- --check
cargo clippy --workspace --all-targets -- -D warnings
cargo test --workspace --release
ruff check python tests
ruff format --check python tests
mypy python/hopper_env
python3 -m mypy.stubtest hopper_env._core --allowlist python/stubtest_allowlist.txt
# CI gates on tracking error: a faithful and an ideal controller on a short run.
hopper-bench score --scenario vertical_short --policy paper_1d --max-abs-error-cm 3.0
hopper-bench score --scenario vertical_short --policy oracle --max-abs-error-cm 0.05
# Last, so that its summary closes the output.
python3 -m pytest -q tests
