"""Exceptions with messages that say what to fix.

Every error that a user can cause by what they pass in (a file, a name, a parameter) is a
:class:`HiroInputError`. The command line prints its message on one line and exits with code 2;
nothing else is caught, so a bug still shows its traceback.
"""

from __future__ import annotations


class HiroError(Exception):
    """Base class of the project's own exceptions."""


class HiroInputError(HiroError):
    """Bad input: a malformed file, a missing column, an unknown name, an impossible parameter.

    The message names the file or argument and the problem, e.g.
    ``tools/knife.toml: [contacts] lists contact_4, but knife.urdf has no link contact_4``.
    """


class ToolDescriptionError(HiroInputError):
    """A tool URDF or its TOML sidecar is malformed or incomplete."""


class UnknownFingerError(HiroInputError):
    """A finger name that HIRO III does not have."""


class UnreachableError(HiroInputError):
    """A contact that the assigned finger cannot reach within its joint limits."""

    def __init__(self, message: str, *, contact: str = "", finger: str = "", distance: float = float("nan")):
        super().__init__(message)
        self.contact = contact
        self.finger = finger
        self.distance = distance


class LogFormatError(HiroInputError):
    """A log file that does not follow ``hiro-log/1`` (see the README)."""


class OutputExistsError(HiroInputError):
    """An output that exists already and would be overwritten without ``--force``."""
