"""``python -m photolib codegen [--check]``: regenerate photolib/generated (needs sympy)."""
import sys

HELP = "write photolib/generated from photolib/symbolic; --check only compares"


def add_arguments(parser):
    parser.add_argument("--check", action="store_true",
                        help="regenerate in memory; exit 1 and print a diff when the committed files are stale")


def run(args):
    from ..symbolic import codegen
    if args.check:
        diff = codegen.check()
        if diff:
            sys.stdout.write(diff)
            print("photolib/generated is stale: run `python -m photolib codegen`", file=sys.stderr)
            return 1
        print("photolib/generated is up to date")
        return 0
    for name in codegen.write():
        print(f"wrote photolib/generated/{name}")
    return 0
