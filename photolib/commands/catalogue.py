"""``python -m photolib catalogue [--json]``: the catalogue of condition equations."""
import json

from ..conditions import entries, format_table

HELP = "print the catalogue of the paper's condition equations (--json for a list)"


def add_arguments(parser):
    parser.add_argument("--json", action="store_true", help="print a JSON list, one object per entry")


def run(args):
    print(json.dumps(entries(), indent=1) if args.json else format_table())
    return 0
