"""The benchmark harness: ``hopper-bench`` with its eight commands (run, sweep,
reproduce, score, tune, leaderboard, train, compare), declared in ``cli.py``, each
command's body in ``commands/``; the library they share in the other modules
(docs/harness.md, Modules)."""
