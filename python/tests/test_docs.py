"""The examples in the docstrings of the compiled module run and print
what they show (doctest)."""

import doctest

import ris._ris


def test_docstring_examples_hold():
    """Every example of ``ris._ris``'s docstrings passes, and there are some."""
    result = doctest.testmod(ris._ris, verbose=False)
    assert result.attempted >= 10
    assert result.failed == 0
