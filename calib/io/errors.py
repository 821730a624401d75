"""The file formats' errors; each format module (:mod:`calib.io.dataset`, ...) exports its own."""

from __future__ import annotations

from calib.errors import CalibError


class DatasetError(CalibError, ValueError):
    """A dataset or dataset file is malformed (the message names the column, line or field)."""


class PointsFileError(CalibError, ValueError):
    """A point file is malformed; the message names the file, the line and the column."""


class RobotTableError(CalibError, ValueError):
    """A robot-table file is malformed; the message names the file, line and column or key."""


class ModelFileError(CalibError, ValueError):
    """An identified-model file or model dictionary is malformed (the message names the field)."""


class UrdfImportError(CalibError, ValueError):
    """The URDF cannot be read as a six-revolute serial chain; the message says why."""


class FileWriteError(CalibError, OSError):
    """A file could not be written; the message names the path and the system's reason.

    Also an :class:`OSError` (``errno`` and ``filename`` are set), so existing handlers work.
    """

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else super().__str__()
