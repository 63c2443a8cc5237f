"""``python -m mrta_opt.compare``: the harness (:mod:`mrta_opt.experiments.compare`)."""

import sys

from mrta_opt.experiments.compare import RunConfig as RunConfig
from mrta_opt.experiments.compare import main as main
from mrta_opt.experiments.compare import run as run

if __name__ == "__main__":
    sys.exit(main())
