"""Every exception class the project defines derives from :class:`calib.errors.CalibError`."""

from __future__ import annotations

import importlib
import inspect
import pkgutil

from calib.errors import CalibError

PACKAGES = ("calib", "sim", "scenarios", "models")

#: Modules whose classes are already on the base (must stay so); the rest are being converted.
CONVERTED = (
    "calib.axis",
    "calib.errors",
    "calib.ik",
    "calib.io.errors",
    "calib.kinematics",
    "scenarios.io",
)


def _exception_classes() -> dict[str, type]:
    found: dict[str, type] = {}
    for package_name in PACKAGES:
        package = importlib.import_module(package_name)
        names = [package_name] + [
            info.name
            for info in pkgutil.walk_packages(package.__path__, prefix=f"{package_name}.")
            if not info.name.endswith("__main__")
        ]
        for name in names:
            module = importlib.import_module(name)
            for _, cls in inspect.getmembers(module, inspect.isclass):
                if (
                    cls.__module__ == name
                    and issubclass(cls, BaseException)
                    and not issubclass(cls, Warning)
                ):
                    found[f"{name}.{cls.__qualname__}"] = cls
    return found


#: Control flow, not errors: a signal turned into a KeyboardInterrupt must unwind through every
#: ``except Exception`` like Ctrl-C does, so it may not be a CalibError (an Exception).
CONTROL_FLOW = {"scenarios.harness.Terminated"}


def _not_on_base(modules: tuple[str, ...] | None = None) -> list[str]:
    return sorted(
        name
        for name, cls in _exception_classes().items()
        if not issubclass(cls, CalibError)
        and name not in CONTROL_FLOW
        and (modules is None or cls.__module__ in modules)
    )


def test_control_flow_exceptions_are_interrupts_not_errors() -> None:
    found = _exception_classes()
    for name in CONTROL_FLOW:
        assert issubclass(found[name], KeyboardInterrupt)
        assert not issubclass(found[name], Exception)


def test_the_walk_finds_the_known_classes() -> None:
    found = _exception_classes()
    for name in ("calib.ik.UnreachableTargetError", "scenarios.io.OutputFolderError"):
        assert name in found


def test_converted_modules_define_only_calib_errors() -> None:
    assert _not_on_base(CONVERTED) == []


def test_bad_input_errors_stay_value_errors() -> None:
    from calib.axis import AxisRegistrationError
    from calib.ik import ConfigurationFlipError, UnreachableTargetError
    from calib.kinematics import JointLimitError
    from scenarios.io import OutputFolderError

    for cls in (
        AxisRegistrationError,
        ConfigurationFlipError,
        UnreachableTargetError,
        JointLimitError,
        OutputFolderError,
    ):
        assert issubclass(cls, CalibError) and issubclass(cls, ValueError)


def test_every_exception_class_subclasses_calib_error() -> None:
    assert _not_on_base() == []


def test_every_exception_class_under_calib_derives_from_calib_error() -> None:
    found = {name: cls for name, cls in _exception_classes().items() if name.startswith("calib.")}
    # the walk reaches the sub-packages' errors modules
    for name in (
        "calib.errors.InvalidInputError",
        "calib.io.errors.DatasetError",
        "calib.kinematics.JointLimitError",
        "calib.cli.errors.InputError",
    ):
        assert name in found
    assert sorted(name for name, cls in found.items() if not issubclass(cls, CalibError)) == []


def test_generic_errors_keep_the_builtin_bases() -> None:
    from calib.errors import InvalidInputError, InvalidTypeError

    assert issubclass(InvalidInputError, CalibError) and issubclass(InvalidInputError, ValueError)
    assert issubclass(InvalidTypeError, CalibError) and issubclass(InvalidTypeError, TypeError)


def test_calib_raises_no_plain_builtin_error() -> None:
    """``raise ValueError(...)`` or ``TypeError`` would bypass the base: calib raises its own."""
    import ast
    from pathlib import Path

    calib_dir = Path(__file__).resolve().parents[1] / "calib"
    plain = []
    for path in sorted(calib_dir.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Raise) and node.exc is not None:
                exc = node.exc.func if isinstance(node.exc, ast.Call) else node.exc
                if isinstance(exc, ast.Name) and exc.id in ("ValueError", "TypeError"):
                    plain.append(f"{path.relative_to(calib_dir.parent)}:{node.lineno}")
    assert plain == []
