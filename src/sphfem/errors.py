"""Errors shared by the systems of a simulation."""


class Unstable(RuntimeError):
    """The run went unstable (NaN, inverted element, particles lost, time step collapsed); the message says how."""


class OutputError(RuntimeError):
    """The run folder cannot be written (unwritable, full disk, another case's results); the message is one line."""
