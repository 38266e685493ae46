"""Progress of long work: a bar on a terminal, plain periodic log lines otherwise.

Nothing long is silent: loops report through :func:`iterate`, opaque calls (a controller
set-up, a tube step) through :func:`heartbeat`, and library code that logs one record per
unit of work (the tube's ``X*_k`` lines, the ``paper-milp`` set-up's LP (10) step pairs)
through :func:`status_lines`. When stderr is not a terminal (a log file, CI, a pipe) no
carriage-return bar is drawn; a line is logged at most every ``every`` seconds instead,
so the log stays readable. On a terminal, :func:`status_lines` keeps one line updated in
place; log handlers call :func:`clear_status` before writing a line of their own.
"""

from __future__ import annotations

import contextlib
import logging
import sys
import threading
import time
from collections.abc import Callable, Iterable, Iterator
from typing import TextIO, TypeVar

__all__ = ["StatusAwareHandler", "clear_status", "heartbeat", "is_terminal", "iterate",
           "plural", "status_lines"]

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


#: What is drawn on the terminal's status line now (None: no status line is shown).
_STATUS: dict[str, object] = {"text": None, "stream": None}
_STATUS_LOCK = threading.Lock()


def clear_status() -> None:
    """Erase the in-place status line (if one is drawn) so that a log line starts clean.

    Log handlers writing to the same terminal call this before each line; the status
    line is redrawn by the next progress update.
    """
    with _STATUS_LOCK:
        stream = _STATUS["stream"]
        if _STATUS["text"] is not None and stream is not None:
            stream.write("\r\x1b[K")  # type: ignore[attr-defined]
            stream.flush()  # type: ignore[attr-defined]
            _STATUS["text"] = None


class StatusAwareHandler(logging.StreamHandler):
    """A stream handler that writes its line under the status line, then redraws it.

    The CLI logs through it, so that a log line (a warning, a heartbeat) never runs into
    the in-place status line of :func:`status_lines` on a terminal.
    """

    def emit(self, record: logging.LogRecord) -> None:
        """Erase the status line, write ``record`` as a line, redraw the status line.

        Parameters
        ----------
        record : logging.LogRecord
            The record to write.
        """
        with _STATUS_LOCK:
            text, stream = _STATUS["text"], _STATUS["stream"]
        if text is None:
            super().emit(record)
            return
        clear_status()
        super().emit(record)
        _draw(stream, str(text))  # type: ignore[arg-type]


def _draw(stream: TextIO, text: str) -> None:
    width = 120
    with contextlib.suppress(OSError, ValueError):
        import shutil

        width = max(20, shutil.get_terminal_size((120, 24)).columns - 1)
    with _STATUS_LOCK:
        stream.write("\r" + text[:width] + "\x1b[K")
        stream.flush()
        _STATUS["text"], _STATUS["stream"] = text, stream


@contextlib.contextmanager
def status_lines(logger: str, *,
                 match: Callable[[logging.LogRecord], tuple[int, int, str] | None],
                 desc: str, unit: str = "step", enabled: bool = True,
                 every: float = 5.0) -> Iterator[None]:
    """Turn a logger's per-unit records into progress while the block runs.

    On a terminal (stderr is a TTY) one status line is updated in place:
    ``desc: 3/20 steps, <detail>, 0.12 s/step (1 s)``; the matched records are not printed
    as lines. Otherwise the matched records become plain lines ``desc: 3/20 steps,
    <detail> (12 s)`` at most every ``every`` seconds (INFO; the last unit is always
    reported when the block ran ``every`` seconds or more), the others are dropped.

    Parameters
    ----------
    logger : str
        Name of the logger whose records report the units of work.
    match : callable
        ``match(record) -> (done, total, detail)`` for a record that reports progress
        (``done`` of ``total`` units finished, ``detail`` a short text), ``None`` for any
        other record (which is passed on unchanged).
    desc : str
        What is running (the start of each line).
    unit : str, default "step"
        Name of a unit (pluralised).
    enabled : bool, default True
        False: do nothing (no level change, no filter). Nothing is done either when the
        logger does not show INFO records (``-q``, ``--no-progress``, an application
        that did not configure logging).
    every : float, default 5.0
        Seconds between plain lines when stderr is not a terminal.

    Yields
    ------
    None
        The block runs with the logger's level lowered to DEBUG and a filter installed
        first; both are restored at exit, and the status line is cleared.
    """
    log_ = logging.getLogger(logger)
    if not enabled or not log_.isEnabledFor(logging.INFO):  # -q, --no-progress, a library
        yield
        return
    tty = is_terminal()
    stream = sys.stderr
    t0 = time.perf_counter()
    last = [t0]  # off a terminal, a block shorter than ``every`` logs nothing (as iterate)

    def text(done: int, total: int, detail: str, now: float) -> str:
        rate = f", {(now - t0) / done:.3g} s/{unit}" if done else ""
        return (f"{desc}: {done}/{plural(total, unit)}{', ' + detail if detail else ''}"
                f"{rate if tty else ''} ({now - t0:.0f} s)")

    def progress_filter(record: logging.LogRecord) -> bool:
        got = match(record)
        if got is None:
            return True
        done, total, detail = got
        now = time.perf_counter()
        if tty:
            _draw(stream, text(done, total, detail, now))
            return False
        if now - last[0] < every and not (done >= total and now - t0 >= every):
            return False
        last[0] = now
        record.msg, record.args = text(done, total, detail, now), None
        record.levelno, record.levelname = logging.INFO, "INFO"
        return True

    old_level = log_.level
    log_.setLevel(logging.DEBUG)
    log_.filters.insert(0, progress_filter)  # before any throttle of the CLI
    try:
        yield
    finally:
        with contextlib.suppress(ValueError):
            log_.filters.remove(progress_filter)
        log_.setLevel(old_level)
        if tty:
            clear_status()
