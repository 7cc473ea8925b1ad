"""Command line: ``python -m photolib SUBCOMMAND``.

Each subcommand is a module in photolib/commands/ with ``HELP``,
``add_arguments(parser)`` and ``run(args) -> exit code``.

Exit codes (docs/project-format.md): 0 done, 1 the computation failed,
2 bad input or usage, 130 interrupted (Ctrl-C), 141 standard output
closed by its reader, 143 terminated (SIGTERM).  An interruption prints
one line, never a traceback; outputs being written are removed again
(photolib.project.outputs).
"""
import argparse
from contextlib import contextmanager
import importlib
import os
import pkgutil
import signal
import sys

from . import __version__, commands

INTERRUPTED, BROKEN_PIPE, TERMINATED = 130, 141, 143


class Terminated(BaseException):
    """Raised by the SIGTERM handler, so that cleanups run as for Ctrl-C."""


def _subcommands(only=None):
    """(name, module) of every subcommand; of ``only`` alone when a module of that name is that command.

    Running one command imports its module only (the others bring the simulators, the BAL and COLMAP
    readers ...: a tenth of the start-up of ``adjust``).
    """
    infos = sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name)
    if only is not None and only in {info.name for info in infos}:
        module = importlib.import_module(f"{commands.__name__}.{only}")
        if getattr(module, "NAME", only) == only:
            yield only, module
            return
    for info in infos:
        module = importlib.import_module(f"{commands.__name__}.{info.name}")
        yield getattr(module, "NAME", info.name), module     # NAME: a subcommand named by a keyword ("import")


EXIT_CODES = """exit codes:
  0    done
  1    the computation failed (a clean message says what failed)
  2    bad input or usage (every problem of the file is listed)
  130  interrupted (Ctrl-C); 141 standard output closed by its reader; 143 terminated (SIGTERM)"""


def program_name():
    """``photolib`` when run as the installed command, else ``python -m photolib``."""
    return "photolib" if os.path.basename(sys.argv[0] or "") == "photolib" else "python -m photolib"


def build_parser(only=None):
    """The parser of every subcommand, or of the subcommand ``only`` alone (see :func:`_subcommands`)."""
    parser = argparse.ArgumentParser(prog=program_name(),
                                     description="Relative control for extraterrestrial photogrammetry (Mikhail 1970).",
                                     epilog=EXIT_CODES, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action="version", version=f"photolib {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    for name, module in _subcommands(only):
        p = sub.add_parser(name, help=module.HELP, description=module.HELP, epilog=EXIT_CODES,
                           formatter_class=argparse.RawDescriptionHelpFormatter)
        module.add_arguments(p)
        p.set_defaults(run=module.run)
    return parser


def _terminate(signum, frame):
    raise Terminated()


@contextmanager
def _sigterm_raises():
    """SIGTERM raises :class:`Terminated` while a command runs (main thread only)."""
    try:
        previous = signal.signal(signal.SIGTERM, _terminate)
    except (ValueError, OSError):          # not the main thread: leave signals alone
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def say(text):
    """One line on stderr; an unusable stderr is ignored."""
    try:
        print(text, file=sys.stderr, flush=True)
    except (OSError, ValueError, AttributeError):
        pass


def silence_stdout():
    """Point standard output at /dev/null (after EPIPE), so that the exit flush cannot fail again."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError, AttributeError):
        pass


def main(argv=None):
    with _sigterm_raises():
        try:
            words = sys.argv[1:] if argv is None else list(argv)
            args = build_parser(words[0] if words and not words[0].startswith("-") else None).parse_args(argv)
            return args.run(args) or 0
        except KeyboardInterrupt:
            say("interrupted (Ctrl-C)")
            return INTERRUPTED
        except Terminated:
            say("terminated (SIGTERM)")
            return TERMINATED
        except BrokenPipeError:
            silence_stdout()
            return BROKEN_PIPE


def console():
    """The installed ``photolib`` command (pyproject ``[project.scripts]``): ``main()`` as the exit code."""
    try:
        sys.exit(main())
    except KeyboardInterrupt:              # Ctrl-C while the modules are imported
        say("interrupted (Ctrl-C)")
        sys.exit(INTERRUPTED)
