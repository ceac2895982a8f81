"""A hand-written height controller plugged into the harness, as a user would write one.

``ApexFeedback`` needs no model: it keeps a running leg setting and shortens it when the
last apex was too low, lengthens it when too high (integral action on the apex error),
with a feed-forward step when the target changes. Score it with::

    PYTHONPATH=python/examples hopper-bench score --scenario vertical \\
        --policy apex_feedback:ApexFeedback --max-abs-error-cm 5

Observation indices are those of ``hopper_env.OBS_NAMES``.
"""

from __future__ import annotations

import numpy as np

import hopper_env

Y_MAX = hopper_env.OBS_NAMES.index("y_max")
Y_D_NEXT = hopper_env.OBS_NAMES.index("y_d_next")


class ApexFeedback:
    """L_set^{k+1} = L_set^k + gain (y_max^k - y_d^{k+1}), clipped to the leg range."""

    def __init__(self, gain: float = 0.12, start: float = 0.27) -> None:
        self.gain = gain
        self.start = start
        self.setting = start

    def reset(self) -> None:
        self.setting = self.start

    def __call__(self, obs: np.ndarray) -> float:
        error = float(obs[Y_MAX]) - float(obs[Y_D_NEXT])
        self.setting = float(np.clip(self.setting + self.gain * error, 0.15, 0.285))
        return self.setting
