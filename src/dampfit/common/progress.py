"""A progress line for long work: shown on a terminal once the work has taken 2 s."""
from __future__ import annotations

import sys
import time


class Progress:
    def __init__(self, label: str, stream=None, after_s: float = 2.0):
        self.label = label
        self.stream = stream or sys.stderr
        self.t0 = time.perf_counter()
        self.after = after_s
        self.last = 0.0
        self.shown = False
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()

    def update(self, n: int, cost: float | None = None, total: int | None = None) -> None:
        now = time.perf_counter() - self.t0
        if now < self.after or now - self.last < (0.2 if self.tty else 5.0):
            return
        self.last = now
        frac = f" {n}/{total}" if total else f" {n} evaluations"
        bar = ""
        if total:
            k = int(30 * n / total)
            bar = " [" + "#" * k + "." * (30 - k) + "]"
        c = "" if cost is None else f", cost {cost:.4g}"
        text = f"{self.label}:{bar}{frac}{c}, {now:.0f} s"
        if self.tty:
            self.stream.write("\r" + text[:100].ljust(100))
        else:
            self.stream.write(text + "\n")
        self.stream.flush()
        self.shown = True

    def done(self) -> None:
        if self.shown and self.tty:
            self.stream.write("\r" + " " * 100 + "\r")
            self.stream.flush()
