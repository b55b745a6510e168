"""``python -m wectune``: the same as the ``wectune`` command."""
import sys

from wectune.cli import main

if __name__ == "__main__":  # worker processes that import this module must not run the CLI
    sys.exit(main())
