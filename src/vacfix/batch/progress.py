"""Progress of a batch: counts and an ETA (data), and a one-line bar that draws them on a stream."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import TextIO


@dataclass(frozen=True)
class BatchProgress:
    """Where a batch is; the driver sends one after every part."""

    total: int
    """Parts in the catalogue."""
    planned: int = 0
    """Planned by this run."""
    failed: int = 0
    """Failed (bad input or an error): recorded, the others go on."""
    skipped: int = 0
    """Unchanged since an earlier run."""
    elapsed_s: float = 0.0
    """Since the tasks were submitted."""
    last: str = ""
    """The part that just finished and what became of it."""
    workers: int = 0
    """Workers of the cluster."""

    @property
    def done(self) -> int:
        return self.planned + self.failed + self.skipped

    @property
    def eta_s(self) -> float | None:
        """Seconds left at the rate of the parts worked on so far (skipped parts cost next to nothing); None until one is."""
        left = self.total - self.done
        worked = self.planned + self.failed
        if left <= 0:
            return 0.0
        if worked == 0 or self.elapsed_s <= 0:
            return None
        return left * self.elapsed_s / worked


def fmt_duration(seconds: float | None) -> str:
    """'1h02m', '3m05s', '42s', or '?'."""
    if seconds is None or not math.isfinite(seconds):
        return "?"
    s = int(round(seconds))
    if s >= 3600:
        return f"{s // 3600}h{s % 3600 // 60:02d}m"
    if s >= 60:
        return f"{s // 60}m{s % 60:02d}s"
    return f"{s}s"


def format_bar(p: BatchProgress, width: int = 24) -> str:
    """``[#########-------]  12/40  planned 10  failed 1  skipped 1  ETA 1m20s``."""
    filled = 0 if p.total == 0 else int(width * p.done / p.total)
    bar = "#" * filled + "-" * (width - filled)
    n = len(str(p.total))
    return (f"[{bar}] {p.done:>{n}}/{p.total}  planned {p.planned}  failed {p.failed}  skipped {p.skipped}  "
            f"ETA {fmt_duration(p.eta_s)}")


class ProgressBar:
    """Draws BatchProgress on a stream: redrawn in place on a terminal, one line per part otherwise."""

    def __init__(self, stream: TextIO, tty: bool | None = None, min_interval_s: float = 0.1) -> None:
        self.stream = stream
        self.tty = stream.isatty() if tty is None else tty
        self.min_interval = min_interval_s
        self._last = 0.0
        self._shown = False

    def __call__(self, p: BatchProgress) -> None:
        try:
            if self.tty:
                now = time.monotonic()
                if p.done < p.total and now - self._last < self.min_interval:
                    return
                self._last = now
                line = format_bar(p)
                tail = f"  {p.last}" if p.last else ""
                self.stream.write("\r\x1b[2K" + (line + tail)[:160])
                self._shown = True
                if p.done >= p.total:
                    self.stream.write("\n")
                    self._shown = False
            else:
                self.stream.write(f"{format_bar(p, 10)}  {p.last}\n")
            self.stream.flush()
        except (BrokenPipeError, ValueError):
            pass

    def close(self) -> None:
        """End a bar left half-drawn (an interrupted batch)."""
        if self._shown:
            try:
                self.stream.write("\n")
                self.stream.flush()
            except (BrokenPipeError, ValueError):
                pass
            self._shown = False
