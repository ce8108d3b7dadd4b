"""Progress of long commands: a tqdm bar on a terminal, a plain line every few seconds otherwise.

Piped or redirected output (CI logs, ``| tee``) gets ``name: done/total (failed) elapsed,
left`` lines at most every ``every_s`` seconds instead of carriage-return frames.
"""

from __future__ import annotations

import sys
import time
from typing import Any, TextIO


class Progress:
    """Count finished jobs (and failures) and show them; use as a context manager."""

    def __init__(self, total: int, desc: str, unit: str = "job", every_s: float = 5.0,
                 stream: TextIO | None = None, tty: bool | None = None) -> None:
        self.total, self.desc, self.unit, self.every_s = total, desc, unit, every_s
        self.stream = sys.stderr if stream is None else stream
        self.done = self.failed = 0
        self.postfix: dict[str, str] = {}
        self._judged = False  # whether any record said success or not (else no "failed")
        self._t0 = self._last = time.monotonic()
        is_tty = self.stream.isatty() if tty is None else tty
        self._bar: Any = None
        if is_tty:
            from tqdm import tqdm

            self._bar = tqdm(total=total, desc=desc, unit=unit, file=self.stream)

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def update(self, record: dict[str, Any] | None = None, n: int = 1,
               **postfix: str) -> None:
        """Count ``n`` finished jobs (a failure when ``record['success']`` is false).

        ``postfix`` values (e.g. ``val_mse="0.0150"``) are shown after the counts until
        replaced.
        """
        self.done += n
        self.failed += int(record is not None and not record.get("success", True))
        self._judged |= record is not None
        self.postfix.update(postfix)
        if self._bar is not None:
            self._bar.update(n)
            counts = {"failed": self.failed} if self._judged else {}
            self._bar.set_postfix(**counts, **self.postfix, refresh=False)
            return
        now = time.monotonic()
        if now - self._last >= self.every_s or self.done >= self.total:
            self._last = now
            self._line(now)

    def _line(self, now: float) -> None:
        el = now - self._t0
        rate = self.done / el if el > 0 else 0.0
        left = f", ~{(self.total - self.done) / rate:.0f} s left" if rate and \
            self.done < self.total else ""
        failed = f" ({self.failed} failed)" if self._judged else ""
        extra = "".join(f", {k} {v}" for k, v in self.postfix.items())
        print(f"{self.desc}: {self.done}/{self.total} {self.unit}s done{failed}, "
              f"{el:.0f} s{left}{extra}", file=self.stream, flush=True)

    def close(self) -> None:
        """Close the bar."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None
