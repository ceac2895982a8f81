# Build the wheels of hopper_env for users' platforms, and an sdist, on a tag push;
# install each wheel on its own platform and run the quick start and a score there.
# Copy to .github/workflows/release.yml (docs/install.md, Wheels for other platforms).
# NOT RUN HERE: this project's CI is `bash scripts/check.sh` on one Linux machine, which
# builds and tests the Linux x86_64 wheel only (scripts/build_wheel.sh, tests/repo/test_wheel.py).
# The Linux build runs the command of scripts/build_wheel.sh, with the lock's maturin
# (requirements/test-py311.txt); tests/repo/test_wheel.py checks both.
name: release wheels

on:
  push:
    tags: ["v*"]
  workflow_dispatch:

jobs:
  wheels:
    strategy:
      fail-fast: false
      matrix:
        include:
          - { os: ubuntu-latest, target: x86_64, args: "--release --zig --compatibility manylinux_2_28 --auditwheel check --out dist" }
          - { os: ubuntu-24.04-arm, target: aarch64, args: "--release --zig --compatibility manylinux_2_28 --auditwheel check --out dist" }
          - { os: macos-latest, target: universal2-apple-darwin, args: "--release --out dist" }
          - { os: windows-latest, target: x64, args: "--release --out dist" }
    runs-on: ${{ matrix.os }}
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.11"
      # The zig linker of --zig (Linux), at the lock's version.
      - name: Install ziglang
        if: runner.os == 'Linux'
        shell: bash
        run: python -m pip install "$(grep -E '^ziglang==' requirements/test-py311.txt)"
      - name: Build the abi3 wheel
        uses: PyO3/maturin-action@v1
        with:
          maturin-version: "1.16.0"
          target: ${{ matrix.target }}
          args: ${{ matrix.args }}
      - uses: actions/upload-artifact@v4
        with:
          name: wheel-${{ matrix.os }}-${{ matrix.target }}
          path: dist/*.whl

  sdist:
    runs-on: ubuntu-latest
    steps:
      - uses: actions/checkout@v4
      - name: Build the sdist
        uses: PyO3/maturin-action@v1
        with:
          maturin-version: "1.16.0"
          command: sdist
          args: --out dist
      - uses: actions/upload-artifact@v4
        with:
          name: sdist
          path: dist/*.tar.gz

  install-test:
    needs: wheels
    strategy:
      fail-fast: false
      matrix:
        os: [ubuntu-latest, ubuntu-24.04-arm, macos-latest, windows-latest]
        # The oldest and the newest Python the one abi3 wheel serves.
        python: ["3.10", "3.13"]
        include:
          - { os: ubuntu-latest, target: x86_64 }
          - { os: ubuntu-24.04-arm, target: aarch64 }
          - { os: macos-latest, target: universal2-apple-darwin }
          - { os: windows-latest, target: x64 }
    runs-on: ${{ matrix.os }}
    steps:
      # Only the files the test reads: no source to build from, and no Rust is set up.
      - uses: actions/checkout@v4
        with:
          sparse-checkout: |
            README.md
            scripts/quickstart.py
          sparse-checkout-cone-mode: false
      - uses: actions/setup-python@v5
        with:
          python-version: ${{ matrix.python }}
      - uses: actions/download-artifact@v4
        with:
          name: wheel-${{ matrix.os }}-${{ matrix.target }}
          path: dist
      - name: Install the wheel
        shell: bash
        run: python -m pip install dist/*.whl
      - name: Quick start and score
        shell: bash
        working-directory: ${{ runner.temp }}
        run: |
          python "$GITHUB_WORKSPACE/scripts/quickstart.py" "$GITHUB_WORKSPACE/README.md"
          hopper-bench score --scenario vertical_short --policy oracle --max-abs-error-cm 0.05
