"""The one progress line of dampfit, for long work: a fit's evaluations, a diagnosis's
candidates, a batch's dampers.

On a terminal it is one line redrawn in place (at most 5 times a second) and cleared when the
work is done; into a file or a pipe it is a line every 5 s, so a log stays short.  Nothing is
shown before the work has taken ``after_s`` (2 s by default): quick commands stay quiet."""
from __future__ import annotations

import sys
import time

WIDTH = 100  # characters of the line on a terminal


class Progress:
    """A progress line on stderr (or ``stream``).

    Parameters
    ----------
    label : str
        What is being done (``"fitting maxwell"``, ``"batch"``).
    total : int, optional
        The number of steps when known: a bar, ``n/total`` and the time left are shown.
    stream : file, optional
        Where the line goes (default ``sys.stderr``).
    after_s : float
        Seconds of work before the line first shows.
    enabled : bool
        ``False``: the object counts but never writes (``--quiet``).
    """

    def __init__(self, label: str, total: int | None = None, stream=None, after_s: float = 2.0,
                 enabled: bool = True):
        self.label = label
        self.total = total
        self.stream = stream or sys.stderr
        self.t0 = time.perf_counter()
        self.after = after_s
        self.enabled = enabled
        self.last = -1.0
        self.shown = False
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()

    def line(self, n: int, cost: float | None = None, total: int | None = None,
             detail: str | None = None, now: float | None = None) -> str:
        """The text of the progress line after ``n`` steps.

        Parameters
        ----------
        n : int
            Steps done.
        cost : float, optional
            The objective (for a fit), shown as ``cost ...``.
        total : int, optional
            The number of steps, overriding the one given at construction; with it a 30-character
            bar, ``n/total`` and the time left (linear extrapolation) are shown.
        detail : str, optional
            Anything else to show (``"2 failed"``).
        now : float, optional
            Elapsed time [s]; the time since construction when not given.

        Returns
        -------
        str
            The line, without a newline.
        """
        total = total if total is not None else self.total
        now = time.perf_counter() - self.t0 if now is None else now
        parts = [f"{self.label}:"]
        if total:
            k = int(30 * min(n, total) / total)
            parts.append("[" + "#" * k + "." * (30 - k) + f"] {n}/{total}")
        else:
            parts.append(f"{n} evaluations")
        text = " ".join(parts)
        if cost is not None:
            text += f", cost {cost:.4g}"
        if detail:
            text += f", {detail}"
        text += f", {now:.0f} s"
        if total and 0 < n < total:
            text += f", about {(total - n) * now / n:.0f} s left"
        return text

    def update(self, n: int, cost: float | None = None, total: int | None = None,
               detail: str | None = None) -> None:
        """Report ``n`` steps done; the line is written only if it is time to.

        Nothing is written while disabled, before ``after_s`` has elapsed, or sooner than 0.2 s
        (terminal, redrawn in place) or 5 s (file or pipe, one line each) after the last line.

        Parameters
        ----------
        n : int
            Steps done.
        cost : float, optional
            The objective (for a fit).
        total : int, optional
            The number of steps, when it became known later.
        detail : str, optional
            Anything else to show.
        """
        if not self.enabled:
            return
        now = time.perf_counter() - self.t0
        if now < self.after or (self.last >= 0 and now - self.last < (0.2 if self.tty else 5.0)):
            return
        self.last = now
        text = self.line(n, cost, total, detail, now)
        if self.tty:
            self.stream.write("\r" + text[:WIDTH].ljust(WIDTH))
        else:
            self.stream.write(text + "\n")
        self.stream.flush()
        self.shown = True

    def done(self) -> None:
        """End the progress line: a line shown on a terminal is cleared.

        The command then prints its result on a clean line; into a file or pipe nothing is written.
        """
        if self.shown and self.tty:
            self.stream.write("\r" + " " * WIDTH + "\r")
            self.stream.flush()
