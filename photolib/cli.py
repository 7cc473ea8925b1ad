"""Command line: ``python -m photolib SUBCOMMAND``.

Each subcommand is a module in photolib/commands/ with ``HELP``,
``add_arguments(parser)`` and ``run(args) -> exit code``.
"""
import argparse
import importlib
import pkgutil

from . import commands


def _subcommands():
    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        yield info.name, importlib.import_module(f"{commands.__name__}.{info.name}")


def build_parser():
    parser = argparse.ArgumentParser(prog="python -m photolib",
                                     description="Relative control for extraterrestrial photogrammetry (Mikhail 1970).")
    sub = parser.add_subparsers(dest="command", required=True)
    for name, module in _subcommands():
        p = sub.add_parser(name, help=module.HELP, description=module.HELP)
        module.add_arguments(p)
        p.set_defaults(run=module.run)
    return parser


def main(argv=None):
    args = build_parser().parse_args(argv)
    return args.run(args) or 0
