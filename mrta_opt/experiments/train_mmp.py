"""``python -m mrta_opt train-mmp``: train the MMP weights on expert demonstrations and save them.

The defaults follow docs/MMP.md section 3: 10 noise-free demonstrations of 20 buildings and
4 robots (200 decisions), the estimator's default settings; the result goes to
``mrta_opt/models/mmp_weights.json``, which the ``mmp`` and ``clustered-mmp`` methods load by
default. Training is deterministic: the same arguments write the same file.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Sequence

import numpy as np

from mrta_opt.blocks.imitation.train import TrainConfig, train
from mrta_opt.blocks.imitation.weights import DEFAULT_WEIGHTS_PATH, save_weights
from mrta_opt.core.errors import InputError

__all__ = ["main"]


def _parser() -> argparse.ArgumentParser:
    from mrta_opt.core.commandline import Parser

    p = Parser(prog="python -m mrta_opt train-mmp",
                description=__doc__.splitlines()[0] if __doc__ else None)
    d = TrainConfig()
    p.add_argument("--n-demos", type=int, default=d.n_demos, help="training instances")
    p.add_argument("--tasks", type=int, default=d.n_tasks, help="buildings per instance")
    p.add_argument("--robots", type=int, default=d.n_robots, help="robots per instance")
    p.add_argument("--seed", type=int, default=d.seed)
    p.add_argument("--tau", type=float, default=d.tau, help="expert Gumbel noise scale")
    p.add_argument("--max-epochs", type=int, default=d.max_epochs)
    p.add_argument("--lam", type=float, default=d.lam, help="L2 regularisation")
    p.add_argument("--loss-scale", type=float, default=d.loss_scale, help="Hamming margin l0")
    p.add_argument("--step0", type=float, default=d.step0, help="alpha_0 of alpha_0/sqrt(t)")
    p.add_argument("-o", "--output", default=str(DEFAULT_WEIGHTS_PATH),
                   help="weights file (default: mrta_opt/models/mmp_weights.json)")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``train-mmp``; returns the exit status (2 on a bad argument, as the CLI does)."""
    try:
        a = _parser().parse_args(list(argv) if argv is not None else sys.argv[1:])
    except SystemExit as e:  # argparse's own exit (2 on errors, 0 on --help)
        return int(e.code) if isinstance(e.code, int) else 2
    if not (math.isfinite(a.tau) and math.isfinite(a.lam)):
        print("error: tau and lam must be finite", file=sys.stderr)
        return 2
    try:
        from mrta_opt.core.io import check_output_path

        check_output_path(a.output)  # before training, so a bad -o wastes no run
        cfg = TrainConfig(n_demos=a.n_demos, n_tasks=a.tasks, n_robots=a.robots, seed=a.seed,
                          tau=a.tau, max_epochs=a.max_epochs, lam=a.lam,
                          loss_scale=a.loss_scale, step0=a.step0)
        t0 = time.perf_counter()
        est, learned = train(cfg)
        seconds = time.perf_counter() - t0
        path = save_weights(learned, a.output)
    except InputError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    tr = learned.training
    print(f"wrote {path}: w = {np.round(learned.weights, 6).tolist()} after {est.n_iter_} epochs "
          f"({'converged' if est.converged_ else 'epoch limit'}), {tr['n_decisions']} decisions, "
          f"train agreement {tr['train_agreement']:.3f}, cosine to theta* "
          f"{tr['cosine_to_expert']:.5f}; {seconds:.3f} s")
    return 0
