"""The gawk value rules the scorers depend on, as spec §8.2–8.3 state them (expected values from the spec)."""

from __future__ import annotations

import pytest

from ciberrato_gym.scoring.awk import differs_from_zero, fields, power, records, to_number, to_string
from ciberrato_gym.scoring.scripts import SCRIPTS, choose_script


@pytest.mark.parametrize(
    ("text", "value"),
    [("2.0", 2.0), ("3abc", 3.0), ("abc", 0.0), ("#", 0.0), ("0x2", 0.0), ("", 0.0), ("-1.5e1x", -15.0), (".5", 0.5)],
)
def test_a_field_counts_as_its_leading_decimal_number(text: str, value: float) -> None:
    # §8.3: "`2.0` → 2, `3abc` → 3, and `abc`, `#`, `0x2` and an empty field → 0"
    assert to_number(text) == value


@pytest.mark.parametrize(("text", "differs"), [("0", False), ("0.0", False), ("-0", False), ("+0", False),
                                               ("0\r", False), ("", True), ("#", True), ("0abc", True)])  # fmt: skip
def test_comparison_with_zero(text: str, differs: bool) -> None:
    # §8.3: "`0`, `0.0`, `-0` and `+0` pass, but an empty field, `#` or `0abc` do not"; a trailing CR is allowed
    assert differs_from_zero(text) is differs


def test_a_variable_never_set_equals_zero() -> None:
    assert differs_from_zero(None) is False  # "A path file with no lines passes this test"


@pytest.mark.parametrize(
    ("value", "text"),
    [(140.0, "140"), (4.25, "4.25"), (1.0, "1"), (0.6, "0.6"), (2 / 3, "0.666667"), (0.3 - 2 / 3, "-0.366667"),
     (-0.0, "0"), (140 * 0.85**4, "73.0809"), (1e6 + 0.5, "1e+06"), (3e20, "300000000000000000000")],
)  # fmt: skip
def test_numbers_print_as_awk_prints_them(value: float, text: str) -> None:
    assert to_string(value) == text


def test_power_by_repeated_squaring() -> None:
    assert power(0.85, 0) == 1.0 and power(0.85, 1) == 0.85
    assert power(0.85, 4) == (0.85 * 0.85) * (0.85 * 0.85)
    assert power(0.85, 3) == 0.85 * (0.85 * 0.85)


def test_records_and_fields() -> None:
    assert records("a\nb\n") == ["a", "b"] and records("a\nb") == ["a", "b"] and records("a\n\n") == ["a", ""]
    assert fields("  0\t0 # c\r") == ["0", "0", "#", "c\r"]  # a CR is no separator


def test_script_choice() -> None:
    line = "".join(" " * 49 + "\n" for _ in range(21))
    cell = "".join(" " * 55 + "\n" for _ in range(27))
    assert choose_script(line).name == "2311" and choose_script(cell).name == "head"
    assert choose_script(cell, "2223").name == "2223" and set(SCRIPTS) == {"head", "2122", "2223", "2309", "2311"}
    with pytest.raises(ValueError, match="unknown scoring script 'x'"):
        choose_script(cell, "x")
