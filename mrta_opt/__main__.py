"""``python -m mrta_opt``: the command line (:mod:`mrta_opt.cli`)."""

import sys

from mrta_opt.cli import main

if __name__ == "__main__":
    sys.exit(main())
