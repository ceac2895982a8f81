"""Reference implementations the tests check the core against (tests/test_scipy_reference.py)."""
