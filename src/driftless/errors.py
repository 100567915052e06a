"""Typed errors. The CLI turns every DriftlessError into one line and exit code 2."""

SHOWN_CHARS = 80  # a value echoed in a message is cut to this many characters


def shown(value) -> str:
    """``repr(value)`` for a message, cut to SHOWN_CHARS characters (a 100 kB argument is not
    echoed whole).

    Args:
        value: anything.
    Returns:
        str.
    """
    r = repr(value)
    return r if len(r) <= SHOWN_CHARS else f"{r[:SHOWN_CHARS]}... ({len(r)} characters)"


class DriftlessError(Exception):
    """Base class of every error the package raises on purpose (bad input, failed stage)."""


class ConfigError(DriftlessError, ValueError):
    """A configuration or data file is invalid; the message names the field and the value."""

    def __init__(self, message: str, field: str | None = None, value=None):
        super().__init__(message)
        self.field = field
        self.value = value


class DomainError(DriftlessError, ValueError):
    """A state lies outside the domain where an approximation (AWAF fit) is valid."""


class GaitFailure(DriftlessError):
    """A walking step could not be completed: fall, friction, clearance, monotonicity, integration.

    ``kind`` is one of ``normal_force``, ``friction``, ``impact_friction``, ``clearance``,
    ``theta_monotonic``, ``liftoff``, ``scuff``, ``integration``, ``no_impact``, ``step_back`` (a
    step back not found or not tracked, ``walk.step_back``), and in MuJoCo ``fall`` and ``slip``;
    ``where`` says when (time or theta, and the step index).
    """

    def __init__(self, kind: str, message: str, step: int | None = None, at: float | None = None):
        super().__init__(f"{kind}: {message}")
        self.kind = kind
        self.step = step
        self.at = at
