"""The errors that reach the user as a one-line message (and, from the command line, exit status 2).

    raise InputError("walk.mot: $stance 4 asked for, but the recording holds 3 usable stances")
    str(exc)                              # 'walk.mot: stance 4 asked for, ...'    (the Python argument)
    exc.render()                          # 'walk.mot: --stance 4 asked for, ...'  (the command line's flag)

The library names the arguments of its functions (``$mass``, ``$fit``, ``$stance``): a caller of
``footsim.identify(..., mass=70)`` reads ``mass``, never a flag it did not type. The command line
(footsim.cli) and the studio's page render the same message with its flags (:data:`FLAGS`).
"""
from __future__ import annotations

import re
from collections.abc import Mapping

_ARGUMENT = re.compile(r"\$([A-Za-z_][A-Za-z0-9_]*)")

FLAGS = {"source": "--inputs", "zero": "--no-zero", "mass_sd": "--mass KG:SD"}
"""The command line's flag for each library argument whose flag is not ``--`` and its name (dashes for
underscores): :meth:`InputError.render`'s default, for the command line and the studio's page alike."""


def plain(text: str) -> str:
    """``text`` with each ``$name`` written as the library's argument ``name`` (the Python API, JSON)."""
    return _ARGUMENT.sub(r"\1", text)


def with_flags(text: str, flags: Mapping[str, str] = FLAGS) -> str:
    """``text`` with each ``$name`` written as ``flags[name]`` (default ``--name`` with dashes): the
    command line's and the studio's form of an error or warning."""
    return _ARGUMENT.sub(lambda m: flags.get(m[1], "--" + m[1].replace("_", "-")), text)


class InputError(Exception):
    """Bad input: a malformed file, a missing column, an impossible parameter or argument.

    The message is one line and names the file and line/column, the parameter, or the argument.
    An argument of a library function is written ``$name`` in the message: ``str(exc)`` shows it
    as ``name``, :meth:`render` as the command line's flag for it.
    """

    def __init__(self, message: str) -> None:
        super().__init__(message)
        self.template = message

    def __str__(self) -> str:
        return plain(self.template)

    @property
    def arguments(self) -> tuple[str, ...]:
        """The library arguments the message names, in order."""
        return tuple(dict.fromkeys(_ARGUMENT.findall(self.template)))

    def render(self, flags: Mapping[str, str] = FLAGS) -> str:
        """The message with each ``$name`` written as ``flags[name]`` (default ``--name`` with dashes)."""
        return with_flags(self.template, flags)


class DivergenceError(Exception):
    """The integration left the physical range (NaN, infinity or metres of travel)."""


class StaleBuildError(RuntimeError):
    """generated/ does not match the derivation: run ``make derive``."""
