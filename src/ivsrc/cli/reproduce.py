"""``ivsrc reproduce``: the paper's Section 3, every run, then the figures and tables."""

from __future__ import annotations

import argparse

from .common import bar

__all__ = ["main", "run"]


def run(args: argparse.Namespace) -> list[str]:
    """Every run, then the files (checked before the runs); the paths written."""
    from ivsrc.paper.report import check_reproduction_out, write_reproduction
    from ivsrc.paper.reproduce import reproduce

    check_reproduction_out(args.out, args.fmt, args.dpi)  # before the runs, not after them
    progress, close = bar(args.no_progress)
    try:
        result = reproduce(with_design=not args.no_design, progress=progress)
        paths = write_reproduction(result, args.out, progress=progress, fmt=args.fmt,
                                   dpi=args.dpi)
    finally:
        close()
    return [str(p) for p in paths]


def main(args: argparse.Namespace) -> int:
    """``ivsrc reproduce``: say every file written."""
    for path in run(args):
        print(f"wrote {path}")
    return 0
