"""The one progress line of long jobs (a crush, a scene run), on stderr."""

from __future__ import annotations

import sys
import time

import numpy as np


class ProgressLine:
    """Status on stderr: one refreshed line on a terminal (every 0.5 s); in a
    log (not a terminal) a plain line at the start, every 10 s and at the end."""

    def __init__(self, enabled: bool):
        self.enabled = enabled and sys.stderr is not None
        self.tty = self.enabled and sys.stderr.isatty()
        self.every = 0.5 if self.tty else 10.0
        self.last = -np.inf
        self.pending = ""

    def show(self, text: str):
        if not self.enabled:
            return
        now = time.perf_counter()
        if now - self.last >= self.every:
            sys.stderr.write("\r" + text[:120].ljust(120) if self.tty else text + "\n")
            sys.stderr.flush()
            self.last = now
            self.pending = ""
        else:
            self.pending = text

    __call__ = show  # a progress callback (bcm.simulation.run_scene)

    def close(self):
        if not self.enabled:
            return
        if self.tty:
            sys.stderr.write("\r" + self.pending[:120].ljust(120) + "\n" if self.pending else "\n")
        elif self.pending:
            sys.stderr.write(self.pending + "\n")
        sys.stderr.flush()
