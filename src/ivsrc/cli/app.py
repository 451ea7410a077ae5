"""The command line's one entry: run the command the flags name, its errors as one line.

Exit status: 0 done; 1 no design (``design``) or an infeasible motion
(``check``); 2 bad input, or a motion ``simulate`` refuses as infeasible;
3 a ``simulate`` run that did not settle (final error over ``--settle-tol``)
or diverged, or a sweep whose every draw failed; 4 a sweep whose executor
failed (``--resume`` continues it); 130 interrupted (Ctrl-C).
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import warnings
from collections.abc import Sequence

from ivsrc._parser import (
    COMMANDS,
    EXIT_BAD_INPUT,
    EXIT_EXECUTOR,
    EXIT_INTERRUPTED,
    EXIT_NOT_SETTLED,
    NEEDS,
    defaults,
    parse,
)
from ivsrc.errors import DivergedError, ExecutorError, IvsrcError, ParameterError, interrupted

from .common import BOX_FLAGS, FLAGS, SCENARIO_KEYS, error_line

__all__ = ["main", "run_args", "COMMANDS"]


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``ivsrc`` command; returns the exit status (the module's)."""
    return run_args(parse(argv))


#: Warnings about the libraries' own future, not about this run's numbers.
_NOT_THE_USERS = (DeprecationWarning, PendingDeprecationWarning, ImportWarning, ResourceWarning)


def _names(args: argparse.Namespace) -> dict[str, str]:
    """The flag of each library name, for this command and run."""
    from .simulate import names

    box = {} if args.command in ("simulate", "compare") else BOX_FLAGS
    out = {**FLAGS, **box, **(names(args) if args.command != "reproduce" else {})}
    if args.command == "compare":  # it has no --controller: a scenario file's is its own
        out.pop("controller")
    if getattr(args, "mjcf", None):  # the robot is the --mjcf file
        out["robot"] = "--mjcf"
    if getattr(args, "scenario", None):  # the file is what to mend, not a flag
        out = {k: v for k, v in out.items() if not _in_the_file(v, args.command)}
        out.update({k: f"the scenario's {v}" for k, v in SCENARIO_KEYS.items()})
    return out


def _in_the_file(flag: str, command: str) -> bool:
    """Whether ``flag`` (a FLAGS value) sets what a scenario file holds on ``command``."""
    from .flags import SCENARIO_DESTS

    truth = ("mass_error", "payload", "payload_at", "viscous", "coulomb", "noise_q", "seed")
    dests = SCENARIO_DESTS + (truth if command in ("simulate", "compare") else ())
    return not flag.startswith("--") or any(
        part.strip()[2:].replace("-", "_") in dests for part in flag.split(","))


def _check_empty(args: argparse.Namespace) -> None:
    """An empty text given to a flag (``--mjcf ''``) is refused, never read as left out."""
    for dest, value in vars(args).items():
        texts = value if isinstance(value, list) else [value]
        if dest != "command" and any(isinstance(x, str) and not x.strip() for x in texts):
            raise ParameterError(f"--{dest.replace('_', '-')}", value, "a non-empty value")


def _check_needs(args: argparse.Namespace) -> None:
    """A flag given without the flag it means something beside (:data:`NEEDS`): refused."""
    given = defaults(args.command)

    def set_(flag: str) -> bool:
        dest = flag[2:].replace("-", "_")
        return dest in given and getattr(args, dest, None) != given[dest]

    for flag, (needed, why) in NEEDS.items():
        if set_(flag) and not set_(needed):
            value = getattr(args, flag[2:].replace("-", "_"))
            raise ParameterError(flag, value, f"given with {needed} ({why})")


def _say_warnings(caught: list[warnings.WarningMessage]) -> None:
    """Each distinct warning a run raised, as one line of ours, not Python's two-line form.

    They are numeric trouble the checks before the run did not foresee (numpy's
    overflow or invalid value). A library's deprecation notices are not the user's.
    """
    seen: dict[tuple[str, str, str], None] = {}
    for w in caught:
        if not issubclass(w.category, _NOT_THE_USERS):
            where = f"{os.path.basename(w.filename)}:{w.lineno}"
            seen.setdefault((str(w.message).splitlines()[0], w.category.__name__, where), None)
    for message, category, where in seen:
        print(f"ivsrc: warning: {message} ({category} at {where}; the run's numbers may not be "
              "trustworthy)", file=sys.stderr)


def run_args(args: argparse.Namespace) -> int:
    """Run the command ``args`` names (parsed by :func:`ivsrc._parser.parse`); the exit status."""
    try:
        _check_empty(args)
        _check_needs(args)
        # Only the command that runs is imported: a simulate loads no sweep, no design.
        command = importlib.import_module(f"{__package__}.{args.command}")
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                status: int = command.main(args)
            finally:
                _say_warnings(caught)
        return status
    except DivergedError as exc:
        print(error_line(exc, _names(args)), file=sys.stderr)
        return EXIT_NOT_SETTLED
    except ExecutorError as exc:
        print(error_line(exc, _names(args)), file=sys.stderr)
        return EXIT_EXECUTOR
    except IvsrcError as exc:
        print(error_line(exc, _names(args)), file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        # Ctrl-C: one line, the shell's status for SIGINT; files are written whole or not at all.
        print("ivsrc: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except SystemError as exc:
        # A Ctrl-C that lands inside a compiled kernel's call surfaces as a SystemError
        # whose cause is the KeyboardInterrupt (numba); it is still an interruption.
        if not interrupted(exc):
            raise
        print("ivsrc: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        # The reader closed the pipe (`| head`): stop quietly, as a Unix tool does.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0
