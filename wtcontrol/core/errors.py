"""The project's errors and warnings: one base class for each.

Every error wtcontrol raises on purpose is a :class:`WtcontrolError`, and also keeps the
standard base that says what kind of error it is (``ParameterError`` is a ``ValueError``,
``SimulationError`` a ``RuntimeError``), so ``except ValueError`` still catches bad input.
``except wtcontrol.core.errors.WtcontrolError`` catches them all; the command line does, and
exits with the class's :attr:`~WtcontrolError.exit_code`.
"""

from __future__ import annotations

__all__ = ["WtcontrolError", "WtcontrolWarning", "EXIT_FAILURE", "EXIT_INPUT", "EXIT_MODEL"]

EXIT_FAILURE = 1  # a command stopped on an error that is neither of the two below
EXIT_INPUT = 2  # bad input: wrong file, unknown key, value out of range
EXIT_MODEL = 3  # the model failed (stall, collapse, solver) where success was required


class WtcontrolError(Exception):
    """Base of every error wtcontrol raises on purpose."""

    #: the command line's exit status when a command stops on this error
    exit_code: int = EXIT_FAILURE


class WtcontrolWarning(UserWarning):
    """Base of every warning wtcontrol emits (filter them all with this class)."""
