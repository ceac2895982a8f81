#!/usr/bin/env bash
# Builds the one wheel that installs without Rust: the binding against the stable ABI
# (pyo3's abi3-py310, python/Cargo.toml), so one cp310-abi3 wheel serves CPython 3.10 and
# later, linked by zig (the ziglang package, requirements/tools.in) against old glibc
# symbols and checked by maturin's auditwheel, so that it carries the manylinux_2_28 tag
# (docs/install.md, The wheel). The builtin scenarios are compiled into the extension.
# examples/ci/release.yml runs the same maturin command on Linux (tests/repo/test_wheel.py
# compares them).
#
#   bash scripts/build_wheel.sh          # into dist/
#   bash scripts/build_wheel.sh OUTDIR   # into OUTDIR
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-dist}"
maturin build --release --zig --compatibility manylinux_2_28 --auditwheel check --out "$out"
