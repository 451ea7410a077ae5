"""``python -m ivsrc`` and the ``ivsrc`` command."""

import sys

#: Exit status after Ctrl-C (the CLI's ``EXIT_INTERRUPTED``: 128 + SIGINT).
INTERRUPTED = 130


def run() -> int:
    """The ``ivsrc`` command: parse the flags, then import and run the command.

    The parser (:mod:`ivsrc._parser`) loads nothing heavy, so ``--help``,
    ``--version`` and a mistyped flag answer before numpy, SciPy, numba and
    Pinocchio are imported; a Ctrl-C during those imports is said too.
    """
    from ._parser import parse

    args = parse()
    try:
        from .cli import run_args
    except KeyboardInterrupt:
        print("ivsrc: interrupted", file=sys.stderr)
        return INTERRUPTED
    return run_args(args)


if __name__ == "__main__":  # pragma: no cover - run as a program
    sys.exit(run())
