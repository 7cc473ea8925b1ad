import sys

try:
    from .cli import main
    sys.exit(main())
except KeyboardInterrupt:              # Ctrl-C while the modules are imported
    print("interrupted (Ctrl-C)", file=sys.stderr)
    sys.exit(130)
