"""Progress and notes on stderr for the verbs: which progress to show, a bar per finished stage, notes.

Progress follows contract §1: a bar on a terminal, none with ``--quiet``; where stderr is not a
terminal (a log file, a batch job) long runs print a plain line every few per cent instead.
"""
from __future__ import annotations

import sys


def progress_mode(args) -> str:
    """How a long run reports on stderr: ``"bar"`` on a terminal, ``"lines"`` (``sph.run.Progress``) when stderr
    is not one, ``"none"`` with ``--quiet``."""
    if getattr(args, "quiet", False):
        return "none"
    return "bar" if sys.stderr.isatty() else "lines"


def show_progress(args) -> bool:
    """Progress bars (stages, video tracking) are on unless ``--quiet`` or stderr is not a terminal (contract §1)."""
    return progress_mode(args) == "bar"


def print_notes(verb: str, source, notes) -> None:
    """Notes about the input file ``source`` (e.g. ``sph.scene.fill_note``), one line each on stderr, whatever
    ``--quiet`` says: they are about what the user wrote, not progress."""
    for note in notes:
        print(f"pipeline {verb}: note: {source}: {note}", file=sys.stderr)


def print_summary(args, verb: str, lines) -> None:
    """A successful run's summary of what it understood, one line each on stderr, unless ``--quiet``."""
    if not getattr(args, "quiet", False):
        for line in lines:
            print(f"pipeline {verb}: {line}", file=sys.stderr)


class Stages:
    """A stage bar on stderr (one tick per finished stage, e.g. ingest, derive, write) when ``progress``."""

    def __init__(self, progress: bool, desc: str, total: int):
        self.bar = None
        if progress:
            from tqdm import tqdm

            self.bar = tqdm(total=total, desc=desc, unit="stage", leave=False)

    def __enter__(self):
        return self

    def done(self, name: str) -> None:
        if self.bar is not None:
            self.bar.set_postfix_str(name)
            self.bar.update(1)

    def skip(self) -> None:
        """One stage fewer than planned (e.g. no video to track)."""
        if self.bar is not None:
            self.bar.total -= 1
            self.bar.refresh()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()

    def __exit__(self, *exc):
        self.close()
