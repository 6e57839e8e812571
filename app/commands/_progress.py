"""Progress of the CLI's long work on stderr, drawn by tqdm; nothing at all when quiet.

:class:`Progress` draws one bar per label (a learning stage, a task of an experiment, a
sweep's cases), one after the other: a new label's bar closes the last one (the stages
of long work follow each other). A bar appears at its label's first report, so work
refused before it starts prints only its error line; under ``--json`` (``quiet``) no
bar is drawn and stderr stays empty.
"""

from __future__ import annotations

import sys
from types import TracebackType
from typing import IO, Any

__all__ = ["Progress"]


class Progress:
    """Bars on ``file`` (stderr), one per label in turn; a context manager that closes
    the last.

    Args:
        quiet: draw nothing (``--json``).
        total: the count a bar goes to (100: a fraction shown as a percentage).
        unit: what it counts (``%``, ``case``, ``demo``).
        file: where the bars go (default: stderr).
    """

    def __init__(
        self, quiet: bool, *, total: int = 100, unit: str = "%", file: IO[str] | None = None
    ) -> None:
        self.quiet, self.total, self.unit = quiet, total, unit
        self._file = file
        self._label: str | None = None
        self._current: Any = None

    def _bar(self, label: str) -> Any:
        if label != self._label:
            from tqdm import tqdm

            self.close()
            fmt = "{desc} {percentage:3.0f}%|{bar}| [{elapsed}<{remaining}]"
            bar = tqdm(
                total=self.total,
                desc=label,
                unit=self.unit,
                file=self._file or sys.stderr,
                bar_format=fmt if self.unit == "%" else None,
                dynamic_ncols=True,
            )
            self._label, self._current = label, bar
        return self._current

    def start(self, label: str) -> None:
        """Draw ``label``'s bar at 0 now (work whose first step takes a while)."""
        if not self.quiet:
            self._bar(label)

    def __call__(self, label: str, fraction: float) -> None:
        """``label``'s work is ``fraction`` (0-1) done."""
        if self.quiet:
            return
        bar = self._bar(label)
        target = round(min(1.0, max(0.0, fraction)) * self.total)
        if target > bar.n:
            bar.update(target - bar.n)

    def advance(self, label: str, n: int = 1) -> None:
        """``n`` more of ``label``'s ``total`` items are done."""
        if not self.quiet:
            self._bar(label).update(n)

    def write(self, line: str) -> None:
        """A line above the bars (what one finished item was)."""
        if self.quiet:
            return
        from tqdm import tqdm

        tqdm.write(line, file=self._file or sys.stderr)

    def close(self) -> None:
        """Close the current bar (if any)."""
        if self._current is not None:
            self._current.close()
        self._label, self._current = None, None

    def __enter__(self) -> Progress:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()
