"""``python -m photolib determinability [--json] [--seed N] [--equivalences]``: what each case of the paper determines."""
import json

from ..sequential.paper import equivalences, format_table, paper_cases

HELP = "print which of the seven absolute-orientation parameters each case of the paper determines (--json for a list)"


def add_arguments(parser):
    parser.add_argument("--json", action="store_true",
                        help="print a JSON list, one object per case (case, rank, determined, free, singular_values, ...)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the simulated scene (default 0)")
    parser.add_argument("--equivalences", action="store_true",
                        help="also check the paper's equivalences and claims")


def run(args):
    rows = paper_cases(seed=args.seed)
    checks = equivalences(seed=args.seed) if args.equivalences else None
    if args.json:
        out = rows if checks is None else {"cases": rows, "equivalences": checks}
        print(json.dumps(out, indent=1))
        return 0
    print(format_table(rows))
    if checks is not None:
        print()
        for c in checks:
            print(f"{'holds ' if c['holds'] else 'FAILS '} {c['claim']}: {c['sense']}")
    return 0
