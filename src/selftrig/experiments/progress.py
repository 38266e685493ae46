"""Progress of long work: a bar on a terminal, plain periodic log lines otherwise.

Nothing long is silent: loops report through :func:`iterate` and opaque calls (a controller
set-up, a tube step) through :func:`heartbeat`. When stderr is not a terminal (a log file,
CI, a pipe) no carriage-return bar is drawn; a line is logged at most every
``every`` seconds instead, so the log stays readable.
"""

from __future__ import annotations

import contextlib
import logging
import sys
import threading
import time
from collections.abc import Iterable, Iterator
from typing import TypeVar

__all__ = ["heartbeat", "is_terminal", "iterate", "plural"]

log = logging.getLogger("selftrig")

T = TypeVar("T")


def plural(n: int, word: str, many: str | None = None) -> str:
    """``"1 run"``, ``"2 runs"``; ``many`` for irregular plurals."""
    return f"{n} {word if n == 1 else (many or word + 's')}"


def is_terminal() -> bool:
    """Whether stderr is an interactive terminal (then progress bars are drawn)."""
    try:
        return bool(sys.stderr.isatty())
    except (AttributeError, ValueError):  # closed or replaced stream
        return False


def iterate(items: Iterable[T], *, total: int, desc: str, unit: str = "run",
            enabled: bool = True, every: float = 10.0) -> Iterator[T]:
    """Yield ``items`` with progress: a tqdm bar on a terminal, else a line every ``every`` s.

    The plain lines read ``desc: 40/100 runs (12 s)`` and the last one gives the total.
    """
    if not enabled:
        yield from items
        return
    if is_terminal():
        from tqdm import tqdm

        yield from tqdm(items, total=total, desc=desc, unit=unit, leave=False)
        return
    t0 = last = time.perf_counter()
    done = 0
    for item in items:
        yield item
        done += 1
        now = time.perf_counter()
        if now - last >= every and done < total:
            log.info("%s: %d/%s (%.0f s)", desc, done, plural(total, unit), now - t0)
            last = now
    if time.perf_counter() - t0 >= every:
        log.info("%s: %s in %.0f s", desc, plural(done, unit), time.perf_counter() - t0)


@contextlib.contextmanager
def heartbeat(what: str, *, every: float = 5.0, enabled: bool = True) -> Iterator[None]:
    """Log ``what: still running (N s)`` after ``every`` s, then at doubling intervals.

    The interval doubles up to one minute, so an hour-long computation logs ~60 lines.
    For calls that report nothing themselves (a MILP set-up, a long tube step). The lines
    come from a daemon timer thread; the block itself is not interrupted.
    """
    if not enabled:
        yield
        return
    stop = threading.Event()
    t0 = time.perf_counter()

    def beat() -> None:
        wait = every
        while not stop.wait(wait):
            log.info("%s: still running (%.0f s)", what, time.perf_counter() - t0)
            wait = min(2.0 * wait, 60.0)  # 5, 10, 20, 40, 60, 60 ... s: a long wait stays short

    thread = threading.Thread(target=beat, name="selftrig-heartbeat", daemon=True)
    thread.start()
    try:
        yield
    finally:
        stop.set()
        thread.join()
