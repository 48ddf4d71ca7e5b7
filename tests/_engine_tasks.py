"""Module-level task functions for tests/test_engine.py (a Dask worker must import them)."""


def square(x):
    return x * x


def add_shared(shared, x):
    return shared["k"] + x


def fail_on_three(x):
    if x == 3:
        raise ValueError("three is refused")
    return x
