import sys

from wectune.cli import main

sys.exit(main())
