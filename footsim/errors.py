"""The errors that reach the user as a one-line message and exit status 2."""


class InputError(Exception):
    """Bad input: a malformed file, a missing column, an impossible parameter.

    The message is one line and names the file and line/column, or the parameter.
    The command-line runners print it and exit with status 2.
    """


class DivergenceError(Exception):
    """The integration left the physical range (NaN, infinity or metres of travel)."""


class StaleBuildError(RuntimeError):
    """generated/ does not match the derivation: run ``make derive``."""
