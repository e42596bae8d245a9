"""Exceptions raised by the library."""


class Cancelled(Exception):
    """The caller's ``is_cancelled`` callback asked the computation to stop."""
