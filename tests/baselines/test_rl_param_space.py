"""A racing search space from a TOML file (issue 21, item 2): name, low, high, log, integer, default.

Every mistake is one error naming the file, the ``[[param]]`` table and the field.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from baselines.rl.param_space import Param, defaults, distributions, load_space

GOOD = """
[[param]]
name = "KP"
low = 0.05
high = 5.0
log = true
default = 0.5

[[param]]
name = "LOOKAHEAD"
low = 1
high = 8
integer = true
default = 3
"""


def test_a_space_file_gives_its_parameters_distributions_and_first_candidate(tmp_path: Path) -> None:
    path = tmp_path / "space.toml"
    path.write_text(GOOD, encoding="utf-8")
    space = load_space(path)
    assert space == (Param("KP", 0.05, 5.0, log=True, default=0.5), Param("LOOKAHEAD", 1, 8, integer=True, default=3))
    dists = distributions(space)
    assert type(dists["KP"]).__name__ == "FloatDistribution" and dists["KP"].log
    assert type(dists["LOOKAHEAD"]).__name__ == "IntDistribution" and (dists["LOOKAHEAD"].low, dists["LOOKAHEAD"].high) == (1, 8)
    assert defaults(space) == {"KP": 0.5, "LOOKAHEAD": 3} and isinstance(defaults(space)["LOOKAHEAD"], int)
    assert defaults((Param("a", 0, 1),)) is None


@pytest.mark.parametrize(
    ("table", "words"),
    [
        ('name = "KP"\nlow = 1', "[[param]] 1 (KP): missing high"),
        ('name = "KP"\nlow = 2\nhigh = 1', "(KP): low = 2 must be below high = 1"),
        ('name = "KP"\nlow = 0\nhigh = 1\nlog = true', "(KP): log = true needs low > 0"),
        ('name = "N"\nlow = 0.5\nhigh = 3\ninteger = true', "(N): integer = true needs whole low and high"),
        ('name = "KP"\nlow = 0\nhigh = 1\nstep = 0.1', "(KP): unknown field 'step'"),
        ('name = "KP"\nlow = 0\nhigh = 1\ndefault = 2', "(KP): default = 2 is outside [0, 1]"),
        ('name = "KP"\nlow = "0"\nhigh = 1', "(KP): low = '0' is not a finite number"),
        ('name = "KP"\nlow = 0\nhigh = 1\nlog = 1', "(KP): log = 1 must be true or false"),
        ('name = "K P"\nlow = 0\nhigh = 1', "[[param]] 1: name = 'K P' must be"),
    ],
)
def test_each_mistake_is_named_with_its_file_table_and_field(tmp_path: Path, table: str, words: str) -> None:
    path = tmp_path / "space.toml"
    path.write_text("[[param]]\n" + table + "\n", encoding="utf-8")
    with pytest.raises(ValueError) as err:
        load_space(path)
    assert str(err.value).startswith(f"{path}: ") and words in str(err.value)


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("", "no [[param]] table"),
        ("[[param]\n", "not TOML"),
        ("x = 1\n", "unknown key 'x'"),
        ('[[param]]\nname = "a"\nlow = 0\nhigh = 1\n[[param]]\nname = "a"\nlow = 0\nhigh = 2\n', "'a' is defined twice"),
        ('[[param]]\nname = "a"\nlow = 0\nhigh = 1\ndefault = 0\n[[param]]\nname = "b"\nlow = 0\nhigh = 2\n',
         "'b' has no default while others do"),
    ],
)
def test_a_file_that_is_no_space_is_refused_in_one_line(tmp_path: Path, text: str, words: str) -> None:
    path = tmp_path / "space.toml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ValueError) as err:
        load_space(path)
    assert str(err.value).startswith(f"{path}: ") and words in str(err.value) and "\n" not in str(err.value)
