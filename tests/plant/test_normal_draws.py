"""Normal numbers drawn a block at a time are the generator's sequence, in order."""

from __future__ import annotations

import numpy as np

from plant.normal_draws import BLOCK, NormalDraws


def test_takes_of_any_size_give_the_generators_own_sequence() -> None:
    draws = NormalDraws(np.random.default_rng(11))
    sizes = [10, 1, 10, 3, BLOCK - 5, 10, 1, 2 * BLOCK + 7, 10]  # across block ends, and longer
    taken = [x for size in sizes for x in draws.take(size)]
    direct = np.random.default_rng(11)
    expected = np.concatenate([direct.standard_normal(size) for size in sizes]).tolist()
    assert taken == expected  # bit for bit
    assert all(len(draws.take(size)) == size for size in (0, 1, 10))
