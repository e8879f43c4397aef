"""`python -m vlgrasp.cli ...` is the `vlgrasp` console command (`vlgrasp.cli.main.main`)."""

import sys

from vlgrasp.cli.main import main

if __name__ == "__main__":
    sys.exit(main())
