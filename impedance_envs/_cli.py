"""How every command-line script of the checkout (``train``, ``eval``, ``benchmarks``, ``agents``) reports a
bad argument: one line naming it, exit status 2 (argparse's ``parser.error`` convention), and no half-made
output directory left behind. Anything else keeps its traceback: that is a bug to see.

A script's ``main(argv)`` is ``run_cli(build_parser(), body, argv)``; ``body(args)`` raises
:class:`UsageError` (directly, or from a library ``ValueError`` inside :func:`blame`) and creates its output
directories with :func:`output_dir`, which remembers what this invocation created so that a usage error
removes it again.
"""

from __future__ import annotations

import argparse
import shutil
from contextlib import contextmanager
from pathlib import Path
from typing import Any
from collections.abc import Callable, Iterator

#: Directories created by :func:`output_dir` during the current :func:`run_cli` call (outermost first).
_created: list[Path] = []


class UsageError(SystemExit):
    """A bad command-line argument or input file; the message starts with the argument's name.

    A :class:`SystemExit`, so that a script body called directly (``train.train.train(args)``) still ends
    with the message rather than a traceback; :func:`run_cli` gives it the exit status 2."""


@contextmanager
def blame(argument: str, *types: type[BaseException]) -> Iterator[None]:
    """Turn ``types`` (default ValueError) raised inside into a :class:`UsageError` naming ``argument``:
    library validation (a ValueError naming the field) of a value that came from the command line."""
    caught = types or (ValueError,)
    try:
        yield
    except UsageError:
        raise
    except caught as exc:
        raise UsageError(f"{argument}: {exc}") from exc


def int_at_least(low: int) -> Callable[[str], int]:
    """An argparse ``type``: an integer >= ``low`` (argparse reports anything else naming the argument)."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer >= {low}, got {text!r}") from None
        if value < low:
            raise argparse.ArgumentTypeError(f"expected an integer >= {low}, got {value}")
        return value

    parse.__name__ = f"integer >= {low}"
    return parse


def output_dir(path: str | Path, argument: str) -> Path:
    """``mkdir -p path``; a path that is a file or cannot be created is a :class:`UsageError` naming
    ``argument``. The outermost directory this call creates is removed again if the run ends in a usage
    error."""
    path = Path(path)
    missing = [p for p in (path, *path.parents) if not p.exists()]
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsageError(f"{argument} {str(path)!r}: cannot create the directory ({exc.strerror or exc})") from None
    if missing:
        _created.append(missing[-1])
    return path


def run_cli(parser: argparse.ArgumentParser, body: Callable[[argparse.Namespace], Any],
            argv: list[str] | None = None) -> Any:
    """``body(parser.parse_args(argv))``; a :class:`UsageError` prints ``<prog>: error: <message>`` (one line)
    and exits with status 2 after removing the directories this invocation created."""
    args = parser.parse_args(argv)
    _created.clear()
    try:
        return body(args)
    except UsageError as exc:
        for path in reversed(_created):
            shutil.rmtree(path, ignore_errors=True)
        message = " ".join(str(exc).split())
        parser.exit(2, f"{parser.prog}: error: {message}\n")
    finally:
        _created.clear()
