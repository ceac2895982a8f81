"""The benchmark harness: ``hopper-bench`` (run, reproduce, score)."""
