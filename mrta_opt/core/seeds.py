"""One seed of any size, handed to libraries whose seeds have a narrower range.

:func:`mrta_opt.solve` takes any whole number ``>= 0`` as a seed, and numpy's
generators take one too. scikit-learn's ``random_state`` stops at ``2**32 - 1``, and HiGHS'
``random_seed`` at ``2**31 - 1``. A seed past either limit made a method crash, or made HiGHS
reject the option, which the assignment method then reported as ``no_solution``.
"""

from __future__ import annotations

import numpy as np

__all__ = ["HIGHS_SEED_LIMIT", "SKLEARN_SEED_LIMIT", "native_seed"]

#: scikit-learn's ``random_state`` is at most ``2**32 - 1``.
SKLEARN_SEED_LIMIT = 2**32
#: HiGHS' ``random_seed`` option is at most ``2**31 - 1``.
HIGHS_SEED_LIMIT = 2**31


def native_seed(seed: int, limit: int) -> int:
    """``seed`` if ``0 <= seed < limit``, else a number in ``[0, limit)`` drawn from it.

    Seeds in range are passed on unchanged, so their results stay as they were. A larger seed
    goes through ``SeedSequence(seed)``, whose output is well mixed. A plain ``seed % limit``
    would give seed ``limit`` the same stream as seed 0.

    Examples
    --------
    >>> native_seed(7, 2**32)
    7
    >>> 0 <= native_seed(2**64, 2**32) < 2**32
    True
    """
    if 0 <= seed < limit:
        return int(seed)
    word = int(np.random.SeedSequence(int(seed)).generate_state(1, np.uint64)[0])
    return word % limit
