"""Reference implementations the tests check the core against (tests/env/test_scipy_reference.py)."""
