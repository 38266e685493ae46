"""SIGINT/SIGTERM during a campaign: a flag read by the campaign loop, never a stray exception.

Python's default SIGINT handler raises ``KeyboardInterrupt`` wherever the main thread happens
to be: inside a record write, inside a lock of the logging module, tqdm or the Dask client. A
lock left held that way is how a campaign could print "interrupted" and then hang. Here the
handler only records the signal; the campaign loop polls with a short timeout, writes what has
finished, stops its workers and raises :class:`CampaignInterrupted` itself. The one place
where raising from the handler is right is a job running in the calling process (``workers=1``):
:meth:`StopOnSignal.interruptible` marks it.
"""

from __future__ import annotations

import contextlib
import logging
import signal
import threading
from collections.abc import Iterator
from pathlib import Path
from types import FrameType
from typing import Any

__all__ = ["CampaignInterrupted", "StopOnSignal"]

logger = logging.getLogger(__name__)


class CampaignInterrupted(KeyboardInterrupt):
    """A campaign stopped by SIGINT or SIGTERM after writing every finished record.

    Subclasses :class:`KeyboardInterrupt`, so code that handles Ctrl-C keeps working.

    Parameters
    ----------
    signum : int
        The signal received.
    out_path : Path
        The records file.
    n_recorded : int
        Jobs of the campaign with a record now (all calls together).
    n_jobs : int
        Jobs in the campaign.
    n_dropped : int
        Jobs submitted but unfinished when the campaign stopped (no record; a resume reruns
        them).
    resume_flag : str, default "resume=True"
        How the caller resumes, quoted in the message (the CLI passes ``--resume``).

    Attributes
    ----------
    exit_code : int
        ``128 + signum`` (130 for SIGINT, 143 for SIGTERM), the shell's convention.
    """

    def __init__(self, signum: int, *, out_path: Path, n_recorded: int, n_jobs: int,
                 n_dropped: int, resume_flag: str = "resume=True") -> None:
        self.signum = int(signum)
        self.exit_code = 128 + self.signum
        self.out_path = out_path
        self.n_recorded = n_recorded
        self.n_jobs = n_jobs
        self.n_dropped = n_dropped
        try:
            name = signal.Signals(self.signum).name
        except ValueError:  # pragma: no cover - not a standard signal
            name = f"signal {self.signum}"
        stopped = (f"; {n_dropped} unfinished job{'s' if n_dropped != 1 else ''} stopped, to "
                   "be rerun" if n_dropped else "")
        super().__init__(
            f"interrupted by {name}: {n_recorded} of {n_jobs} jobs recorded in {out_path}"
            f"{stopped}; continue with {resume_flag}"
        )


class StopOnSignal:
    """Context manager turning SIGINT/SIGTERM into a stop request for the campaign loop.

    Handlers are installed only from the main thread and only over the default ones (a
    caller's own handler is left in place); the previous handlers are restored on exit.
    """

    def __init__(self) -> None:
        self.signum: int | None = None
        self._raise_now = False
        self._raised = False
        self._previous: dict[int, Any] = {}

    @property
    def requested(self) -> bool:
        """True once a signal has been received."""
        return self.signum is not None

    def _handler(self, signum: int, frame: FrameType | None) -> None:
        del frame
        if self.signum is None:
            self.signum = signum
            # no logging here: the handler may run while the logging lock is held
        if self._raise_now and not self._raised:
            self._raised = True
            raise KeyboardInterrupt  # caught by the campaign loop, re-raised typed

    @contextlib.contextmanager
    def interruptible(self) -> Iterator[None]:
        """Within this block a (pending or new) stop request raises ``KeyboardInterrupt``."""
        if self.requested and not self._raised:
            self._raised = True
            raise KeyboardInterrupt
        self._raise_now = True
        try:
            yield
        finally:
            self._raise_now = False

    def __enter__(self) -> StopOnSignal:
        if threading.current_thread() is not threading.main_thread():
            return self
        defaults: dict[int, Any] = {signal.SIGINT: signal.default_int_handler}
        if hasattr(signal, "SIGTERM"):
            defaults[signal.SIGTERM] = signal.SIG_DFL
        for sig, default in defaults.items():
            current = signal.getsignal(sig)
            if current is default:
                self._previous[sig] = signal.signal(sig, self._handler)
        return self

    def __exit__(self, *exc: object) -> None:
        for sig, previous in self._previous.items():
            signal.signal(sig, previous)
        self._previous.clear()
