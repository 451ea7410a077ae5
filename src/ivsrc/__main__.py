"""``python -m ivsrc`` and the ``ivsrc`` command."""

import sys

#: Exit status after Ctrl-C (the CLI's ``EXIT_INTERRUPTED``: 128 + SIGINT).
INTERRUPTED = 130


def run() -> int:
    """The ``ivsrc`` command: :func:`ivsrc.cli.main`, with a Ctrl-C during its imports said too.

    The first run in a new environment spends seconds importing (and compiling) the
    libraries before the CLI's own handler is in place.
    """
    try:
        from .cli import main
    except KeyboardInterrupt:
        print("ivsrc: interrupted", file=sys.stderr)
        return INTERRUPTED
    return main()


if __name__ == "__main__":  # pragma: no cover - run as a program
    sys.exit(run())
