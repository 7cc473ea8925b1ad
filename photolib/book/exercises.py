"""The checks of the book's exercises: each tells a student whether an answer is right without showing it.

Every chapter ends with exercises: a markdown cell tagged ``exercise`` (the question), a code cell tagged
``solution`` (the worked solution, which sets ``answer_NN_k``) and a code cell tagged ``check``. The check
computes the expected value itself (another way than the solution does) and calls one of the functions
below with ``globals().get("answer_NN_k")``; it prints one line only:

* ``answer_NN_k: correct``
* ``answer_NN_k: not yet answered`` (the variable is not set: a student copy, solutions emptied)
* ``answer_NN_k: not right yet: <hint>`` (the hint says which way the answer is off, never the value)

A check never raises on a student's answer, whatever its type.
"""
import numpy as np

from ..leastsquares.linalg import numerical_rank

CORRECT = "correct"
NOT_ANSWERED = "not yet answered"


def _say(name, verdict, hint=""):
    """Print the one line of the verdict (returns nothing, so a check cell shows the printed line only)."""
    text = f"{name}: {verdict}" if verdict != "not right yet" else f"{name}: not right yet: {hint}"
    print(text)


def _as_array(value):
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return None
    return array if np.all(np.isfinite(array)) else None


def check(name, answer, expected, tol=1e-6, hint=""):
    """A number (or an array of numbers) within ``tol`` of ``expected``, element by element.

    ``tol`` is absolute; for a relative tolerance pass ``tol=r * abs(expected)``. The hint says whether a
    scalar answer is too large or too small, then adds ``hint``.
    """
    if answer is None:
        return _say(name, NOT_ANSWERED)
    given, wanted = _as_array(answer), np.asarray(expected, dtype=float)
    if given is None:
        return _say(name, "not right yet", "the answer must be a finite number" + (" array" if wanted.ndim else ""))
    if given.shape != wanted.shape:
        return _say(name, "not right yet", f"expected {wanted.size} number(s) in shape {wanted.shape}, "
                                           f"got shape {given.shape}")
    if np.all(np.abs(given - wanted) <= tol):
        return _say(name, CORRECT)
    if wanted.ndim == 0:
        way = "too large" if given > wanted else "too small"
    else:
        way = f"{int(np.sum(np.abs(given - wanted) > tol))} of {wanted.size} numbers are off"
    return _say(name, "not right yet", way + (f"; {hint}" if hint else ""))


def check_count(name, answer, expected, hint=""):
    """A whole number: a rank, a redundancy, a number of conditions or of free directions."""
    if answer is None:
        return _say(name, NOT_ANSWERED)
    if isinstance(answer, bool) or not isinstance(answer, (int, np.integer)) and not (
            isinstance(answer, (float, np.floating)) and float(answer).is_integer()):
        return _say(name, "not right yet", "the answer must be a whole number")
    if int(answer) == int(expected):
        return _say(name, CORRECT)
    way = "too large" if int(answer) > int(expected) else "too small"
    return _say(name, "not right yet", way + (f"; {hint}" if hint else ""))


def check_rank(name, answer, matrix, rtol=1e-8, hint=""):
    """The rank of ``matrix`` (numerical, singular values above ``rtol`` times the largest)."""
    return check_count(name, answer, numerical_rank(matrix, rtol), hint)


def _names(value):
    if isinstance(value, str):
        return frozenset([value.strip().lower()])
    try:
        return frozenset(str(v).strip().lower() for v in value)
    except TypeError:
        return frozenset([str(value).strip().lower()])


def check_choice(name, answer, expected, hint=""):
    """A name or a set of names (a point id, a parameter, an equation number), order and case ignored."""
    if answer is None:
        return _say(name, NOT_ANSWERED)
    given, wanted = _names(answer), _names(expected)
    if given == wanted:
        return _say(name, CORRECT)
    if given < wanted:
        way = "some are missing"
    elif given > wanted:
        way = "one or more too many"
    else:
        way = "not the right choice"
    return _say(name, "not right yet", way + (f"; {hint}" if hint else ""))


def check_with(name, answer, test, hint=""):
    """An answer judged by ``test(answer) -> bool``, a test the check cell writes (a design of control that
    must reach a rank, say); an answer the test cannot handle is "not right yet", never an error."""
    if answer is None:
        return _say(name, NOT_ANSWERED)
    try:
        ok = bool(test(answer))
    except Exception:       # a student's answer of the wrong form: say so, do not crash the check
        ok = False
    return _say(name, CORRECT) if ok else _say(name, "not right yet", hint or "it does not pass the test")
