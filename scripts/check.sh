#!/usr/bin/env bash
# Every test of the project: Rust formatting, lints and tests, the Python package built
# and installed with its locked test, rl and ray extras, Python lint, format and types, pytest, the stub
# check, and a scoring gate.
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TERM_COLOR=never
# The tools and test dependencies come at the exact versions of the lock for this Python
# (requirements/test-py311.txt for CPython 3.11), so the same commit gives the same verdict
# on any day; the package itself is built with the locked maturin and adds nothing to them.
py="$(python3 -c 'import sys; print(f"{sys.version_info[0]}.{sys.version_info[1]}")')"
lock="requirements/test-py${py/./}.txt"
if [ ! -f "$lock" ]; then
    echo "check.sh: no lock for Python $py ($lock); the committed lock is for 3.11: run with Python 3.11, or make one with 'bash scripts/lock.sh $py' (CONTRIBUTING.md, The test lock)" >&2
    exit 2
fi
python3 -m pip install --quiet "$(grep -E '^pip==' "$lock")"
python3 -m pip install --quiet -r "$lock"
python3 -m pip install --quiet --no-deps --no-build-isolation .
python3 scripts/lock_check.py "$lock"
cargo fmt --all -- --check
cargo clippy --workspace --all-targets -- -D warnings
cargo test --workspace --release
ruff check python tests examples scripts research
ruff format --check python tests examples scripts research
mypy
python3 -m mypy.stubtest hopper_env._core --allowlist python/stubtest_allowlist.txt
# CI gates on tracking error: a literal and an ideal controller on a short run.
hopper-bench score --scenario vertical_short --policy paper_1d --max-abs-error-cm 3.0
hopper-bench score --scenario vertical_short --policy oracle --max-abs-error-cm 0.05
# The "Use in CI" job of docs/ci.md, the command of examples/ci/*.yml on the shipped baseline;
# its reports go to the repository root as in CI, checked, then removed.
ci_summary="$(mktemp)"
trap 'rm -f hopper-bench.xml hopper-bench.json "$ci_summary"' EXIT
GITHUB_STEP_SUMMARY="$ci_summary" PYTHONPATH=examples/ci hopper-bench score --policy controller:policy --baseline examples/ci/baseline/summary.json --junit hopper-bench.xml --json hopper-bench.json --github
python3 -c "import xml.etree.ElementTree as E; r = E.parse('hopper-bench.xml').getroot(); assert r.get('failures') == '0' and int(r.get('tests')) > 0"
grep -q PASS "$ci_summary"
# Last, so that its summary closes the output.
python3 -m pytest -q tests
