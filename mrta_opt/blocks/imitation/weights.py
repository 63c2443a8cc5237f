"""The trained-weights file ``mrta_opt/models/mmp_weights.json``: what it holds, how it is read
and written.

The file records the weights with their feature names (so a reordered feature vector cannot be
misread), the seed, a format version, the estimator's settings and a summary of the training
data. :func:`load_weights` validates all of that and raises one :class:`InputError` naming the
file and the field.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from mrta_opt.blocks.imitation.features import FEATURE_NAMES, check_weights
from mrta_opt.core.errors import InputError
from mrta_opt.core.io import read_json, write_json
from mrta_opt.core.version import __version__

__all__ = ["DEFAULT_WEIGHTS_PATH", "FORMAT_VERSION", "LearnedWeights", "load_weights",
           "save_weights"]

#: Where ``python -m mrta_opt train-mmp`` writes and the ``mmp`` methods read by default: package
#: data, found through importlib.resources, so an installed wheel reads the file a checkout does.
#: pip unpacks a wheel, so this is a real file (in site-packages, or the checkout when editable).
DEFAULT_WEIGHTS_PATH = Path(str(resources.files("mrta_opt") / "models" / "mmp_weights.json"))
#: Bumped whenever the meaning of the file's fields changes.
FORMAT_VERSION = 1


@dataclass(frozen=True, eq=False)
class LearnedWeights:
    """Weights and their provenance.

    Attributes
    ----------
    weights
        ``w`` in :data:`~mrta_opt.blocks.imitation.features.FEATURE_NAMES` order.
    seed
        The training seed.
    training
        Summary of the training data and the fit (counts, expert, agreement, epochs).
    estimator
        The :class:`~mrta_opt.blocks.imitation.mmp.MaxMarginPlanner` settings.
    source
        The file it came from, or ``""`` for weights made in memory.
    """

    weights: NDArray[np.float64]
    seed: int
    training: Mapping[str, Any] = field(default_factory=dict)
    estimator: Mapping[str, Any] = field(default_factory=dict)
    source: str = ""

    def to_dict(self) -> dict[str, Any]:
        """The JSON form."""
        return {
            "version": FORMAT_VERSION,
            "mrta_opt_version": __version__,
            "feature_names": list(FEATURE_NAMES),
            "weights": [float(x) for x in self.weights],
            "seed": int(self.seed),
            "estimator": dict(self.estimator),
            "training": dict(self.training),
        }


def save_weights(learned: LearnedWeights, path: str | os.PathLike[str] | None = None) -> Path:
    """Write ``learned`` as JSON, atomically; returns the path written."""
    out = Path(path) if path is not None else DEFAULT_WEIGHTS_PATH
    write_json(out, learned.to_dict())
    return out


def load_weights(path: str | os.PathLike[str] | None = None) -> LearnedWeights:
    """Read and validate a weights file (default: :data:`DEFAULT_WEIGHTS_PATH`).

    Raises
    ------
    InputError
        If the file is missing or unreadable, of another version, has other feature names, or
        non-finite weights.
    """
    if path is not None and not isinstance(path, str | os.PathLike):
        raise InputError("model", f"is {path!r:.60}; expected the path of a weights file")
    src = Path(path) if path is not None else DEFAULT_WEIGHTS_PATH
    raw = read_json(src)
    try:
        if not isinstance(raw, Mapping):
            raise InputError("file", f"holds a {type(raw).__name__}; expected a JSON object")
        if raw.get("version") != FORMAT_VERSION:
            raise InputError("version", f"is {raw.get('version')!r}; expected {FORMAT_VERSION}")
        names = raw.get("feature_names")
        if names != list(FEATURE_NAMES):
            raise InputError("feature_names", f"is {names!r}; expected {list(FEATURE_NAMES)}")
        w = check_weights(raw.get("weights"), "weights")
        seed = raw.get("seed")
        if isinstance(seed, bool) or not isinstance(seed, int):
            raise InputError("seed", f"is {seed!r}; expected a whole number")
        return LearnedWeights(w, seed, dict(raw.get("training") or {}),
                              dict(raw.get("estimator") or {}), str(src))
    except InputError as e:
        raise e.with_source(str(src)) from None
