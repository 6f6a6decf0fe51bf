"""Typed errors of ibis_pin. Each names the offending parameter and the problem."""

from __future__ import annotations


class IbisPinError(Exception):
    """Base class of every error raised on purpose by ibis_pin."""


class ParameterError(IbisPinError, ValueError):
    """A bird parameter (file key) or a function argument is missing or invalid.

    :param key: dotted TOML key (``segments.arm.mass_kg``) or argument name.
    :param problem: what is wrong with it.
    """

    def __init__(self, key: str, problem: str):
        self.key = key
        self.problem = problem
        super().__init__(f"{key}: {problem}")


class TrimError(IbisPinError, RuntimeError):
    """The periodic trim did not converge; the message carries the residual."""


class SolverError(IbisPinError, RuntimeError):
    """A numerical solver failed in a way that cannot be recovered."""
