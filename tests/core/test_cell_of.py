"""cell_of: a point's cell by truncating x/2 and y/2 to int (spec §1), for every number type."""

from __future__ import annotations

import numpy as np
import pytest

from ciberrato_gym.scoring.cells import cell_of, same_cell


@pytest.mark.parametrize(
    ("x", "y", "cell"),
    [
        (3.9, 0.1, (1, 0)),
        (4.0, 1.999, (2, 0)),
        (-1.0, 1.0, (0, 0)),  # truncation toward zero, not floor (§1)
        (-2.5, -0.1, (-1, 0)),
        (27.99, 13.0, (13, 6)),
    ],
)
def test_cell_of_truncates_half_the_coordinates(x: float, y: float, cell: tuple[int, int]) -> None:
    for kind in (float, np.float64, np.float32):
        got = cell_of(kind(x), kind(y))
        assert got == cell and all(type(k) is int for k in got), kind
    assert cell_of(int(x), y) == (int(int(x) / 2), cell[1])


def test_cell_of_a_mixed_pair_and_same_cell() -> None:
    assert cell_of(np.float32(5.0), 3.0) == (2, 1)
    assert same_cell((0.1, 0.1), (1.9, 1.9)) and not same_cell((1.9, 1.9), (2.1, 1.9))


@pytest.mark.parametrize(("value", "error"), [(float("nan"), ValueError), (float("inf"), OverflowError)])
def test_cell_of_refuses_what_int_refuses(value: float, error: type[Exception]) -> None:
    with pytest.raises(error):
        cell_of(value, 1.0)
    with pytest.raises(error):
        cell_of(np.float32(value), 1.0)
