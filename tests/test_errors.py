"""``ivsrc.errors``: one hierarchy whose errors survive the trip from a worker process."""

from __future__ import annotations

import pickle
from concurrent.futures import ProcessPoolExecutor

import pytest

from ivsrc import errors

EVERY_ERROR = [
    errors.IvsrcError("plain"),
    errors.ParameterError("h", -1.0, "a number > 0 [s]"),
    errors.MissingParameterError("--target-deg", "panda has no default motion"),
    errors.PartError("sensor", 3, "an ivsrc.Sensor"),
    errors.ShapeError("theta0", (2,), (3,)),
    errors.NotHurwitzError("surfaces[0]", -1.0, 2.0),
    errors.InfeasibleError("joint1 needs 30 N m > 25 N m", report={"ok": False}),
    errors.MeasurementError(0.5, "q", 1, float("nan"), "check the sensor"),
    errors.DivergedError("joint2", 0.562),
    errors.ExecutorError("the cluster died"),
    errors.StateError("step before reset"),
    errors.RobotError("no joints"),
    errors.UnknownRobotError("pandaa", ["panda", "two_link"]),
    errors.UnknownJointError("joint9", ["joint1", "joint2"]),
    errors.URDFError("/nowhere.urdf", "does not exist"),
    errors.OutputPathError("--json", "/proc/x", "is not a regular file we created"),
    errors.MissingDependencyError("pandas", "pandas", "SimulationResult.to_pandas"),
]


def _raise(error: errors.IvsrcError) -> None:
    raise error


@pytest.mark.parametrize("error", EVERY_ERROR, ids=lambda e: type(e).__name__)
def test_every_error_pickles_with_its_message_and_attributes(error):
    """Unpickled: the same class, message, ``message_for`` and attributes."""
    back = pickle.loads(pickle.dumps(error))
    assert type(back) is type(error) and str(back) == str(error)
    assert back.message_for("--flag") == error.message_for("--flag")
    assert repr(back.__dict__) == repr(error.__dict__)


def test_every_error_class_is_covered():
    """The list above names every error class of the module (a new one joins it)."""
    classes = {c for c in vars(errors).values()
               if isinstance(c, type) and issubclass(c, errors.IvsrcError)}
    assert classes == {type(e) for e in EVERY_ERROR}


def test_a_diverged_error_raised_in_a_worker_arrives_whole():
    """Raised in a process pool's worker: the caller catches a DivergedError with its joint."""
    with ProcessPoolExecutor(1) as pool:
        future = pool.submit(_raise, errors.DivergedError("joint2", 0.562))
        with pytest.raises(errors.DivergedError, match="joint joint2 became non-finite") as info:
            future.result()
    assert info.value.joint == "joint2" and info.value.t == 0.562


def test_a_missing_extra_is_an_import_error_naming_the_package_and_extra():
    """require_extra of a module that is not installed: MissingDependencyError, an ImportError."""
    with pytest.raises(ImportError, match=r'to_thing needs no_such_module_x, which is not '
                       r'installed: pip install "ivsrc\[thing\]"') as info:
        errors.require_extra("no_such_module_x", "thing", "to_thing")
    assert isinstance(info.value, errors.MissingDependencyError)
    assert (info.value.package, info.value.extra) == ("no_such_module_x", "thing")


def test_an_installed_extra_is_the_module_itself():
    """require_extra of an importable module returns that module."""
    import json

    assert errors.require_extra("json", "none", "this test") is json
