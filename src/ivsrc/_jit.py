"""The kernels' two forms: Python while a process is young, numba's once they are hot (private).

A kernel is a small function of the hot paths written once, in the subset of
Python that numba compiles. Importing numba and loading its cached machine
code takes about 1 s (1.03 s for the five kernels of a Panda step, measured),
longer than a short run; so a kernel runs as Python
(the same operations in the same order on IEEE doubles: the same numbers, as
the tests check) until :data:`COMPILE_AFTER` kernel calls in the process, then
every kernel is swapped for its compiled twin. A kernel marked ``eager``
(batches, whole trajectories: one call does the work of thousands) compiles
at its first call. ``IVSRC_JIT`` = ``never``, ``always`` or ``auto`` (the
default) overrides the choice.

numba caches the compiled code in a per-user folder, never next to the
installed package (which may be read-only, and which ``pip`` does not expect
to change): ``NUMBA_CACHE_DIR`` if set, else ``IVSRC_CACHE_DIR``, else the
platform's user cache folder (``~/.cache/ivsrc/numba`` on Linux).
"""

from __future__ import annotations

import os
import tempfile
import threading
import types
from collections.abc import Callable, MutableMapping
from pathlib import Path
from typing import Any, TypeVar

from .errors import ParameterError

#: Kernel calls in a process before the kernels are compiled: a 1 s Panda run makes 4 500,
#: and as Python a Panda step costs about 160 us more, so the switch costs at most what
#: compiling at once would have (numba's 1 s) about twice over.
COMPILE_AFTER = 50_000
#: Environment variables: the mode, and the cache folder.
MODE_ENV = "IVSRC_JIT"
CACHE_ENV = "IVSRC_CACHE_DIR"
MODES = ("auto", "always", "never")
_MARK = "__ivsrc_kernel__"

F = TypeVar("F", bound=Callable[..., Any])

_lock = threading.RLock()
_modules: list[_Module] = []
_calls = 0
_compiled = False


class _Module:
    """One kernel module: its globals, its kernels as written and, once built, their twins."""

    def __init__(self, namespace: MutableMapping[str, Any]) -> None:
        self.namespace = namespace
        self.python = {k: f for k, f in namespace.items() if hasattr(f, _MARK)}
        self.compiled: dict[str, Any] = {}


def kernel(*, inline: bool = False, eager: bool = False) -> Callable[[F], F]:
    """Mark a function of a kernel module as a kernel (the module calls :func:`register`).

    Args:
        inline: numba inlines it into its callers (a scalar helper).
        eager: compile at its first call (one call does the work of thousands).
    """
    def mark(function: F) -> F:
        setattr(function, _MARK, (inline, eager))
        return function

    return mark


def mode() -> str:
    """``IVSRC_JIT``: ``auto`` (also when unset or empty), ``never`` or ``always``.

    Raises:
        ParameterError: ``IVSRC_JIT`` is set to anything else.
    """
    value = os.environ.get(MODE_ENV, "").strip().lower() or "auto"
    if value not in MODES:
        raise ParameterError(MODE_ENV, os.environ[MODE_ENV], "auto, always or never")
    return value


def register(namespace: MutableMapping[str, Any]) -> None:
    """Put stand-ins for the kernels in a module's ``namespace`` (its ``globals()``).

    A stand-in runs the kernel as Python and counts the call; past
    :data:`COMPILE_AFTER` calls (or at once for an ``eager`` kernel, or in
    ``always`` mode) it compiles every kernel and hands over to the twin.
    """
    module = _Module(namespace)
    with _lock:
        _modules.append(module)
        # A bad IVSRC_JIT is said at the first call, not at import (a traceback there).
        if _compiled or os.environ.get(MODE_ENV, "").strip().lower() == "always":
            compile_all()
            return
    for name, function in module.python.items():
        if not getattr(function, _MARK)[0]:  # an inlined helper is called by kernels only
            namespace[name] = _stand_in(module, name, function)


def _stand_in(module: _Module, name: str, function: Callable[..., Any]) -> Callable[..., Any]:
    eager = getattr(function, _MARK)[1]

    def run(*args: Any) -> Any:
        global _calls
        if not _compiled:
            _calls += 1
            chosen = mode()  # read at each call as Python: a bad IVSRC_JIT is refused here
            if chosen == "never" or (chosen == "auto" and not eager and _calls <= COMPILE_AFTER):
                return function(*args)
            compile_all()
        return module.compiled[name](*args)

    run.__wrapped__ = function  # type: ignore[attr-defined]
    run.__doc__, run.__name__ = function.__doc__, name
    return run


def compile_all() -> None:
    """Swap every registered kernel for its numba twin (loaded from the cache when there)."""
    global _compiled
    with _lock:
        import numba

        config: Any = numba.config
        folder, before = _usable(cache_folder()), config.CACHE_DIR
        # numba picks a function's cache folder when it is decorated: set it for
        # ours only, so the user's own numba functions keep theirs.
        config.CACHE_DIR = str(folder) if folder is not None else before
        try:
            for module in _modules:
                if not module.compiled:
                    _twins(numba, module, cache=folder is not None)
        finally:
            config.CACHE_DIR = before
        for module in _modules:
            module.namespace.update(module.compiled)
        _compiled = True


def _twins(numba: Any, module: _Module, cache: bool) -> None:
    """Compile ``module``'s kernels in a namespace of their own, where they call each other."""
    space = dict(module.namespace)
    for name, function in module.python.items():
        twin = types.FunctionType(function.__code__, space, name, function.__defaults__,
                                  function.__closure__)
        twin.__qualname__, twin.__doc__ = function.__qualname__, function.__doc__
        inline = "always" if getattr(function, _MARK)[0] else "never"
        space[name] = module.compiled[name] = numba.njit(cache=cache, inline=inline)(twin)


def cache_folder() -> Path:
    """Where numba's cache of the kernels goes (see the module's docstring)."""
    chosen = os.environ.get("NUMBA_CACHE_DIR") or os.environ.get(CACHE_ENV)
    if chosen:
        return Path(chosen).expanduser()
    import platformdirs

    return Path(platformdirs.user_cache_dir("ivsrc")) / "numba"


def _usable(folder: Path) -> Path | None:
    """``folder`` if it can be made and written to, else None (then nothing is cached).

    Without a folder of ours numba would cache next to the package's sources.
    """
    try:
        folder.mkdir(parents=True, exist_ok=True)
        tempfile.TemporaryFile(dir=folder).close()  # numba's own test of a folder
    except OSError:
        return None
    return folder
