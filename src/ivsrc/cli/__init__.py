"""The command line: ``ivsrc simulate``, ``design``, ``check``, ``sweep`` and ``reproduce``.

Each command is one module that maps its flags to a :class:`ivsrc.Scenario`
(:mod:`.flags`, shared by all), calls the library and formats what it
returns; :mod:`.app` runs the command and turns the library's errors into one
line naming the flag (:mod:`.common`). Angles on the command line are in
degrees (labelled ``-deg``); everything inside is SI. The package imports the
public API and the parser only (``tests/test_layout.py`` checks it).
"""

from __future__ import annotations

from ivsrc._parser import EXIT_BAD_INPUT, EXIT_EXECUTOR, EXIT_INTERRUPTED, EXIT_NOT_SETTLED

from .app import COMMANDS, main, run_args

__all__ = ["main", "run_args", "COMMANDS", "EXIT_BAD_INPUT", "EXIT_INTERRUPTED",
           "EXIT_NOT_SETTLED", "EXIT_EXECUTOR"]
