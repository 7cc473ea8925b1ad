"""The answer checks of the book (photolib/book/exercises.py) say right or wrong without showing the answer."""
import numpy as np
import pytest

from photolib.book.exercises import check, check_choice, check_count, check_rank, check_with


def said(capsys, function, *args, **kwargs):
    assert function(*args, **kwargs) is None            # a check cell shows the printed line only
    return capsys.readouterr().out


@pytest.mark.parametrize("function, answer, expected, verdict", [
    (check, None, 0.123456, "a: not yet answered\n"),
    (check, 0.1234561, 0.123456, "a: correct\n"),
    (check, 0.2, 0.123456, "a: not right yet: too large\n"),
    (check, 0.1, 0.123456, "a: not right yet: too small\n"),
    (check, "about a tenth", 0.123456, "a: not right yet: the answer must be a finite number\n"),
    (check, [1.0, 2.0], [1.0, 2.5], "a: not right yet: 1 of 2 numbers are off\n"),
    (check, [1.0], [1.0, 2.5], "a: not right yet: expected 2 number(s) in shape (2,), got shape (1,)\n"),
    (check_count, 5, 5, "a: correct\n"),
    (check_count, 4.0, 5, "a: not right yet: too small\n"),
    (check_count, 4.5, 5, "a: not right yet: the answer must be a whole number\n"),
    (check_count, True, 1, "a: not right yet: the answer must be a whole number\n"),
    (check_choice, "Front_Panel ", ["front_panel"], "a: correct\n"),
    (check_choice, ["omega"], ["omega", "phi"], "a: not right yet: some are missing\n"),
    (check_choice, ["omega", "phi", "s"], ["omega", "phi"], "a: not right yet: one or more too many\n"),
])
def test_the_verdicts(capsys, function, answer, expected, verdict):
    kwargs = {"tol": 1e-6} if function is check else {}
    assert said(capsys, function, "a", answer, expected, **kwargs) == verdict


def test_a_wrong_answer_never_shows_the_expected_value(capsys):
    out = said(capsys, check, "a", 1.0, 0.7317, tol=1e-3) + said(capsys, check_count, "a", 3, 17)
    assert "0.7317" not in out and "17" not in out


def test_rank_and_test_based_checks(capsys):
    assert said(capsys, check_rank, "r", 1, np.diag([1.0, 1e-14])) == "r: correct\n"
    assert said(capsys, check_rank, "r", 2, np.diag([1.0, 1e-14])) == "r: not right yet: too large\n"
    assert said(capsys, check_with, "w", [1, 2], lambda items: len(items) == 2) == "w: correct\n"
    # an answer the test cannot handle is "not right yet", never an exception in the check cell
    assert said(capsys, check_with, "w", 3, lambda items: items[7] > 0, hint="a list") == "w: not right yet: a list\n"
    assert said(capsys, check_with, "w", None, lambda items: 1 / 0) == "w: not yet answered\n"
