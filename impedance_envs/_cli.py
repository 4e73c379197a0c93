"""How every command-line script of the checkout (``train``, ``eval``, ``benchmarks``, ``agents``) reads its
arguments and reports a bad one: one line naming it, exit status 2 (argparse's ``parser.error`` convention),
and no half-made output directory left behind. Anything else keeps its traceback: that is a bug to see.

A script declares its arguments as one dataclass whose field docstrings are the ``--help`` text, and its
``main(argv)`` is ``run_cli(Args, body, argv)``: :func:`parse` fills the dataclass from the command line with
`tyro <https://brentyi.github.io/tyro/>`_ (``field_name`` -> ``--field-name``; a ``bool`` with a default gives
``--flag`` / ``--no-flag``; a ``Literal`` gives choices; ``list[...]`` takes any number of values), and
``body(args)`` raises :class:`UsageError` (directly, or from a library ``ValueError`` inside :func:`blame`) and
creates its output directories with :func:`output_dir`, which remembers what this invocation created so that a
usage error removes it again. Field annotations from this module add what tyro does not do itself:
:func:`at_least` (an integer with a least value, checked while parsing), :data:`EXTEND` (a list option that may
also be repeated, argparse's ``action="extend"``) and :data:`REMAINDER` (every token after the flag, argparse's
``nargs=REMAINDER``). ``run_cli`` also still takes an ``argparse.ArgumentParser`` in place of the dataclass.
Two of tyro's private APIs are used (hence the pinned version in pyproject.toml): the parse-error hook
``tyro._errors.on_parse_error``, which turns tyro's boxed messages into the one-line convention, and the append
action of a ``PrimitiveConstructorSpec`` behind :data:`EXTEND`.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import shutil
import sys
import typing
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any, TypeVar

import tyro
from tyro.constructors import PrimitiveConstructorSpec

T = TypeVar("T")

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


# --- field annotations for the dataclasses of the scripts ----------------------------------------------


def at_least(low: int) -> PrimitiveConstructorSpec:
    """``Annotated[int, at_least(1)]`` (or ``Annotated[list[int], ...]`` for each value): an integer >= ``low``,
    anything else is reported while parsing, naming the flag."""

    def from_str(args: list[str]) -> int:
        try:
            value = int(args[0])
        except ValueError:
            raise ValueError(f"expected an integer >= {low}, got {args[0]!r}") from None
        if value < low:
            raise ValueError(f"expected an integer >= {low}, got {value}")
        return value

    return PrimitiveConstructorSpec(nargs=1, metavar=f"INT>={low}", instance_from_str=from_str,
                                    is_instance=lambda x: isinstance(x, int) and not isinstance(x, bool),
                                    str_from_instance=lambda x: [str(x)])


class _Extend(PrimitiveConstructorSpec):
    """The spec of :data:`EXTEND`: tyro's append action over groups of values, flattened by :func:`parse`."""


#: ``Annotated[list[str], EXTEND]``: any number of values per occurrence, and the flag may be repeated
#: (``--hp a=1 b=2 --hp c=3`` -> ``["a=1", "b=2", "c=3"]``). tyro appends one list per occurrence; :func:`parse`
#: joins them.
EXTEND = _Extend(nargs="*", metavar="STR [STR ...]", instance_from_str=list,
                 is_instance=lambda x: isinstance(x, list), str_from_instance=list, _action="append")


class _Remainder:
    """The marker type of :data:`REMAINDER`."""

    def __repr__(self) -> str:
        return "REMAINDER"


#: ``Annotated[list[str], REMAINDER]``: every token after the flag, flags included (argparse's
#: ``nargs=argparse.REMAINDER``), e.g. the train.train arguments a sweep passes on. Taken off the command line
#: by :func:`parse` before tyro sees it.
REMAINDER = _Remainder()


def _marked(cls: type, marker_type: type) -> list[str]:
    """Names of the fields of ``cls`` whose annotation carries an instance of ``marker_type``."""
    hints = typing.get_type_hints(cls, include_extras=True)
    return [f.name for f in dataclasses.fields(cls)
            if any(isinstance(m, marker_type) for m in getattr(hints[f.name], "__metadata__", ()))]


def _flag(name: str) -> str:
    return "--" + name.replace("_", "-")


def _usage_message(event: Any) -> str | None:
    """One line for a tyro parse-error event, naming the flag (None: an event this does not know)."""
    from tyro import _errors as E

    def name(arg) -> str:
        return arg.display_name() if arg is not None else ""

    if isinstance(event, E.InstantiationFailure):
        msg = " ".join(str(event.message).split())
        if msg.startswith("Error parsing "):  # "Error parsing --seed: invalid literal ..."
            msg = msg[len("Error parsing "):]
        elif event.argument is not None:
            msg = f"{name(event.argument)}: {msg}"
        return msg
    if isinstance(event, E.InvalidChoice):
        return f"{name(event.argument)}: invalid choice {event.value!r} (choose from {', '.join(event.choices)})"
    if isinstance(event, E.UnrecognizedArgs):
        return f"unrecognized arguments: {' '.join(event.tokens)}"
    if isinstance(event, E.MissingArgs):
        return "the following arguments are required: " + ", ".join(name(a.arg) for a in event.missing_arguments)
    if isinstance(event, E.BadValue):
        nargs = event.argument.lowered.nargs
        if event.reason == "too_few_values":
            return f"{name(event.argument)}: expected {nargs} value{'s' if nargs != 1 else ''}"
        return f"{name(event.argument)}: cannot take the value {event.offending_value!r}"
    return None


def _raise_usage_error(event: Any) -> None:
    message = _usage_message(event)
    if message is not None:
        raise UsageError(message)


def _prog(cls: type | None = None) -> str:
    """``python -m <module>`` of the script that declares ``cls`` (or of ``__main__`` when run as a module), else
    the script's file name (as argparse)."""
    if cls is not None and cls.__module__ != "__main__":
        return f"python -m {cls.__module__}"
    main = sys.modules.get("__main__")
    spec = getattr(main, "__spec__", None)
    if spec is not None and spec.name:
        return f"python -m {spec.name.removesuffix('.__main__')}"
    return os.path.basename(sys.argv[0]) if sys.argv and sys.argv[0] else "prog"


def parse(cls: type[T], argv: list[str] | None = None, *, prog: str | None = None,
          description: str | None = None) -> T:
    """The dataclass ``cls`` filled from ``argv`` (default ``sys.argv[1:]``) by tyro; the field docstrings are the
    ``--help`` text, ``description`` (default: the class docstring) heads it. A bad argument raises
    :class:`UsageError` with one line naming the flag (``--help`` prints and exits 0 as usual)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    rest: dict[str, list[str]] = {}
    for name in _marked(cls, _Remainder):
        if _flag(name) in argv:
            i = argv.index(_flag(name))
            argv, rest[name] = argv[:i], argv[i + 1:]
    try:
        from tyro import _errors
        hook = _errors.on_parse_error(_raise_usage_error)
    except (ImportError, AttributeError):  # another tyro: its own (multi-line) messages, still exit status 2
        from contextlib import nullcontext
        hook = nullcontext()
    with hook:
        args = tyro.cli(cls, args=argv, prog=prog or _prog(cls), description=description)
    changes: dict[str, Any] = {name: [v for group in getattr(args, name) for v in group]
                               for name in _marked(cls, _Extend)}
    changes.update(rest)
    return dataclasses.replace(args, **changes) if changes else args


def given_fields(cls: type, argv: list[str] | None = None) -> set[str]:
    """Names of the fields of ``cls`` that ``argv`` (default ``sys.argv[1:]``) sets (``--name``, ``--name=v``,
    ``--no-name``), e.g. to tell what a resume changes."""
    argv = list(sys.argv[1:] if argv is None else argv)
    flags = {_flag(f.name): f.name for f in dataclasses.fields(cls)}
    flags.update({"--no-" + flag[2:]: name for flag, name in list(flags.items())})
    remainder = {_flag(n) for n in _marked(cls, _Remainder)}
    given = set()
    for token in argv:
        key = token.split("=", 1)[0].replace("_", "-")
        if key in flags:
            given.add(flags[key])
            if key in remainder:
                break
    return given


# --- output and the run ----------------------------------------------------------------------------------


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


def run_cli(spec: type[T] | argparse.ArgumentParser, body: Callable[[T], Any], argv: list[str] | None = None,
            *, description: str | None = None) -> Any:
    """``body(parse(spec, argv))`` for a dataclass ``spec`` (``body(spec.parse_args(argv))`` for an argparse
    parser); a :class:`UsageError`, while parsing or from ``body``, prints ``<prog>: error: <message>`` (one
    line) and exits with status 2 after removing the directories this invocation created."""
    is_parser = isinstance(spec, argparse.ArgumentParser)
    prog = spec.prog if is_parser else _prog(spec)
    _created.clear()
    try:
        args = spec.parse_args(argv) if is_parser else parse(spec, argv, prog=prog, description=description)
        return body(args)
    except UsageError as exc:
        for path in reversed(_created):
            shutil.rmtree(path, ignore_errors=True)
        message = " ".join(str(exc).split())
        sys.stderr.write(f"{prog}: error: {message}\n")
        raise SystemExit(2) from None
    finally:
        _created.clear()
