# Score a controller against a committed baseline on every push and pull request.
# Copy to .github/workflows/controller-score.yml (docs/ci.md, "Use in CI"). The job fails
# when the controller's tracking score is worse than the baseline's beyond the tolerance
# or the paired test over seeds; the JUnit report shows every scenario x seed.
name: controller score

on:
  push:
  pull_request:

jobs:
  score:
    runs-on: ubuntu-latest
    permissions:
      contents: read
      checks: write  # the JUnit report is published as a check run
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.11"
      # From a checkout of hopper_env (the runner image has Rust for the extension).
      # In your own repository: pip install "hopper_env[ci] @ git+https://<host>/<owner>/hopper_env.git"
      - name: Install hopper_env
        run: python -m pip install ".[ci]"
      # --github prints annotations and writes the comparison table to the job summary.
      - name: Score the controller against the baseline
        run: PYTHONPATH=examples/ci hopper-bench score --policy controller:policy --baseline examples/ci/baseline/summary.json --junit hopper-bench.xml --json hopper-bench.json --github
      - name: Publish the JUnit report
        if: always()
        uses: mikepenz/action-junit-report@v4
        with:
          report_paths: hopper-bench.xml
      - name: Keep the reports
        if: always()
        uses: actions/upload-artifact@v4
        with:
          name: hopper-bench-report
          path: |
            hopper-bench.xml
            hopper-bench.json
