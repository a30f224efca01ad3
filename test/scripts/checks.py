"""check(): the assertion of the Python test scripts. A bare `assert` is removed by
`python -O`, so a test written with it would pass whatever happens; check() raises
AssertionError with its message always."""


def check(condition, message=""):
    if not condition:
        raise AssertionError(message)
