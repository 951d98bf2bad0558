"""Errors a user can act on.

Every error raised for bad input or an unsolvable case derives from
:class:`SesSimError`; the CLI prints its one-line message and exits with status 2.
"""


class SesSimError(Exception):
    """Base class of the user-facing errors (bad input, unsolvable cases)."""


class ConfigError(SesSimError):
    """A vessel or run configuration is malformed or non-physical."""


class HydroDataError(SesSimError):
    """A hydrodynamic data file is missing, corrupt or does not match the vessel."""


class EquilibriumError(SesSimError):
    """The static equilibrium could not be found."""
