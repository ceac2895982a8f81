"""The controller a team develops, scored in CI against examples/ci/baseline/.

Replace `policy` with yours: any callable of the float32 observation that returns the
leg setting in metres (or a class instantiated with no arguments; see docs/harness.md,
At a glance). It starts as the paper's 1-D model law, the controller the shipped
baseline was recorded with, so the example passes with a change of exactly zero; every
change you make is then measured against it.
"""

from hopper_env import baselines

policy = baselines.make("paper_1d")
