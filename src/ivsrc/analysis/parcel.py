"""What a worker receives: a pickled job with the folders of the user's parts and robots.

A scenario may name parts of your own (``kind = "module:Class"``, found in its
``paths``) and robots you registered by name. A worker process, or a Dask
cluster's, has neither until it is told: a :class:`Parcel` carries both beside
the pickled job, and :func:`unpack` puts the folders first on ``sys.path`` and
registers the robots, in that order, before it unpickles the job. A sweep's
draws and a design's corners travel this way, so a part of yours runs on any
executor.
"""

from __future__ import annotations

import functools
import pickle
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from ..model.registry import RobotEntry, register_robot, user_entries

__all__ = ["Parcel", "pack", "unpack"]


@dataclass(frozen=True)
class Parcel:
    """A job as a worker receives it (see the module).

    Attributes:
        paths: Folders put first on the worker's ``sys.path``.
        robots: Robots registered by name in the sending process.
        job: The pickled job.
    """

    paths: tuple[str, ...]
    robots: tuple[tuple[str, RobotEntry], ...]
    job: bytes


def pack(job: object, paths: Sequence[str]) -> Parcel:
    """The parcel of ``job`` whose parts are found in ``paths``."""
    return Parcel(tuple(paths), tuple(user_entries().items()), pickle.dumps(job))


@functools.lru_cache(maxsize=4)
def unpack(parcel: Parcel) -> Any:
    """The job, once the parcel's folders and robots are in place (cached per parcel)."""
    for path in reversed(parcel.paths):
        if path not in sys.path:
            sys.path.insert(0, path)
    for name, entry in parcel.robots:
        register_robot(name, entry.urdf, joints=entry.joints, srdf=entry.srdf,
                       state=entry.state, reference=entry.reference, tip=entry.tip,
                       gravity=entry.gravity, replace=True)
    return pickle.loads(parcel.job)
