"""Bounded access to the model: one computation at a time, a limited queue, no waiting forever.

The pipeline is not safe to call from several threads at once, and one inference already uses
every core torch is given, so a server process runs its heavy work (generate, capture) one at
a time behind an ``InferenceGate``. Requests queue for their turn; once ``limit`` are running or
waiting, further ones are refused at once with ``GateBusyError`` (the API answers 503 with
Retry-After), and one that waits longer than ``timeout`` seconds gives up the same way.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager


class GateBusyError(Exception):
    """The queue is full or the wait timed out; ``retry_after`` is a hint in whole seconds."""

    def __init__(self, message: str, retry_after: int) -> None:
        super().__init__(message)
        self.retry_after = retry_after


class InferenceGate:
    """A lock with a bounded queue and a moving estimate of how long one turn takes.

    Args:
        limit: most requests running or waiting at once (>= 1).
        timeout: most seconds a request waits for its turn (> 0).
    """

    def __init__(self, limit: int, timeout: float) -> None:
        if limit < 1 or not timeout > 0:
            raise ValueError(f"need limit >= 1 and timeout > 0, got {limit} and {timeout}")
        self.limit = int(limit)
        self.timeout = float(timeout)
        self._turn = threading.Lock()
        self._count_lock = threading.Lock()
        self._count = 0
        self._mean_seconds = 1.0

    @property
    def in_flight(self) -> int:
        """Requests running or waiting now."""
        return self._count

    def retry_after(self) -> int:
        """Seconds until the queue has likely drained (1 to 300)."""
        return max(1, min(300, math.ceil(self._mean_seconds * max(1, self._count))))

    @contextmanager
    def turn(self) -> Iterator[float]:
        """Wait for this request's turn; yields the seconds it waited.

        Raises:
            GateBusyError: the queue is full, or the turn did not come within ``timeout``.
        """
        with self._count_lock:
            if self._count >= self.limit:
                raise GateBusyError(f"the server is busy ({self._count} requests running or "
                                    f"queued, at most {self.limit}); retry later",
                                    self.retry_after())
            self._count += 1
        try:
            start = time.perf_counter()
            if not self._turn.acquire(timeout=self.timeout):
                raise GateBusyError(f"no turn within {self.timeout:g} s; the server is busy, "
                                    f"retry later", self.retry_after())
            began = time.perf_counter()
            try:
                yield began - start
            finally:
                spent = time.perf_counter() - began
                self._mean_seconds = 0.8 * self._mean_seconds + 0.2 * spent
                self._turn.release()
        finally:
            with self._count_lock:
                self._count -= 1
