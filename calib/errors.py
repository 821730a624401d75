"""The project's one exception base, and the generic errors of bad input.

Every error the project raises on purpose derives from :class:`CalibError`, so a caller can catch
the project's errors in one ``except`` while the specific classes (``DatasetError``,
``IdentificationError``, ...) stay available. The specific classes that are about bad input also
derive from :class:`ValueError`, as they did before the base existed, so existing handlers keep
working. Bad input that no specific class describes (a wrong shape, a NaN, an unknown option) is
an :class:`InvalidInputError`, which is a :class:`ValueError` too; a wrong type is an
:class:`InvalidTypeError`, also a :class:`TypeError`.

Each sub-package keeps its own classes in its ``errors`` module (``calib.ik.errors``,
``calib.io.errors``, ...).
"""

from __future__ import annotations

__all__ = ["CalibError", "InvalidInputError", "InvalidTypeError"]


class CalibError(Exception):
    """Base class of every exception the testbench raises on purpose."""


class InvalidInputError(CalibError, ValueError):
    """Bad input that no more specific error describes (shape, NaN, range, unknown option)."""


class InvalidTypeError(CalibError, TypeError):
    """An argument of the wrong type."""
