"""Campaign progress on stderr with an ETA that is not fooled by the set-up phase.

Each worker's first job also pays for the set-up (spawning the process, importing, computing
the offline data of the problem): with an average or exponentially smoothed rate, that first
completion makes the ETA hours long for a one-minute campaign. Here the ETA is
``remaining / throughput`` where the throughput is measured only over completions after each
of the ``slots`` parallel workers has finished a first job (the later half of the completions
once there are many, so that it follows changes). Until then the line says ``set-up``.

On a terminal the line is redrawn in place (at most 5 times a second); otherwise (a log file, a
pipe, CI) a plain line is written every ``interval`` seconds and at the end, so logs never get
carriage-return fragments.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import TextIO

__all__ = ["CampaignProgress", "format_duration"]


def format_duration(seconds: float) -> str:
    """``m:ss`` or ``h:mm:ss``."""
    s = max(0, round(seconds))
    h, rem = divmod(s, 3600)
    m, sec = divmod(rem, 60)
    return f"{h}:{m:02d}:{sec:02d}" if h else f"{m}:{sec:02d}"


class CampaignProgress:
    """Progress line for ``total`` jobs of which ``initial`` were done before this call.

    Parameters
    ----------
    total, initial : int
        Jobs in the campaign and jobs already recorded (resume).
    desc : str
        Label at the start of the line.
    stream : text stream
        Where to write (stderr); nothing is written when ``enabled`` is false.
    slots : int
        Jobs that run at the same time (worker processes or Dask threads).
    interval : float
        Seconds between plain lines when ``stream`` is not a terminal.
    clock : callable
        Monotonic clock (tests pass a fake one).
    """

    def __init__(self, total: int, initial: int, *, desc: str, stream: TextIO, enabled: bool,
                 slots: int = 1, interval: float = 10.0,
                 clock: Callable[[], float] = time.monotonic) -> None:
        self.total, self.initial, self.desc = total, initial, desc
        self.stream, self.enabled = stream, enabled
        self.slots = max(1, slots)
        self.interval = interval
        self._clock = clock
        self._t0 = clock()
        self._times: list[float] = []
        self._last_draw = -1e9
        isatty = getattr(stream, "isatty", None)
        self.tty = bool(isatty()) if callable(isatty) else False
        self._width = 0

    @property
    def done(self) -> int:
        """Jobs recorded, this call and earlier ones."""
        return self.initial + len(self._times)

    def set_slots(self, slots: int) -> None:
        """Update the number of parallel slots (known once the executor has started)."""
        self.slots = max(1, slots)

    def eta(self) -> float | None:
        """Seconds to completion, or None while the workers are still in their set-up."""
        m = len(self._times)
        remaining = self.total - self.done
        if remaining <= 0:
            return 0.0
        if m <= self.slots:
            return None
        k = max(self.slots, m // 2)
        span = self._times[-1] - self._times[k - 1]
        if span <= 0:
            return None
        rate = (m - k) / span
        return remaining / rate

    def text(self) -> str:
        """The progress line (without line ending)."""
        elapsed = self._clock() - self._t0
        pct = 100.0 * self.done / self.total if self.total else 100.0
        eta = self.eta()
        eta_txt = ("ETA set-up" if eta is None else f"ETA {format_duration(eta)}")
        return (f"{self.desc}: {self.done}/{self.total} jobs ({pct:.0f}%), "
                f"{format_duration(elapsed)} elapsed, {eta_txt}")

    def update(self, n: int = 1) -> None:
        """Count ``n`` completed jobs."""
        now = self._clock()
        self._times.extend([now] * n)
        self.refresh()

    def refresh(self, *, force: bool = False) -> None:
        """Redraw if due (called by the campaign loop on every poll)."""
        if not self.enabled:
            return
        now = self._clock()
        due = 0.2 if self.tty else self.interval
        if not force and now - self._last_draw < due:
            return
        self._last_draw = now
        line = self.text()
        if self.tty:
            pad = max(0, self._width - len(line))
            self._width = len(line)
            self.stream.write("\r" + line + " " * pad)
        else:
            self.stream.write(line + "\n")
        self.stream.flush()

    def close(self) -> None:
        """Write the final state (and end the terminal line)."""
        if not self.enabled:
            return
        self.refresh(force=True)
        if self.tty:
            self.stream.write("\n")
            self.stream.flush()
