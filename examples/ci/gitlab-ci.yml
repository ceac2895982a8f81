# Score a controller against a committed baseline in every pipeline.
# Copy into .gitlab-ci.yml (docs/ci.md, "Use in CI"). The job fails when the controller's
# tracking score is worse than the baseline's beyond the tolerance or the paired test
# over seeds; GitLab shows the JUnit report in the merge request and the pipeline's
# "Tests" tab.
controller-score:
  image: rust:1-bookworm  # Rust builds the extension; Python comes from Debian
  before_script:
    - apt-get update -qq && apt-get install -y -qq python3 python3-venv >/dev/null
    - python3 -m venv /opt/venv
    - . /opt/venv/bin/activate
    # From a checkout of hopper_env. In your own repository:
    # pip install "hopper_env[ci] @ git+https://<host>/<owner>/hopper_env.git"
    - python -m pip install ".[ci]"
  script:
    - PYTHONPATH=examples/ci hopper-bench score --policy controller:policy --baseline examples/ci/baseline/summary.json --junit hopper-bench.xml --json hopper-bench.json
  artifacts:
    when: always
    reports:
      junit: hopper-bench.xml
    paths:
      - hopper-bench.xml
      - hopper-bench.json
