"""The choices of an enumerated option, declared once as ``(key, label)`` pairs.

A module that takes an option of a few choices declares them beside the function that takes the
key, as a tuple of ``(key, label)`` pairs in the order the Processing algorithm lists them (models
store the index, so new choices go at the end): the function validates the key with
:func:`check_choice`, and the plugin builds its enum from the labels and maps the chosen index
back to the key through the same pairs.
"""

from .errors import InputError


def choice_keys(choices):
    """The keys of ``choices``, in their order."""
    return tuple(key for key, _ in choices)


def check_choice(value, choices, name):
    """``value`` if it is a key of ``choices``, else InputError naming the option ``name``."""
    keys = choice_keys(choices)
    if value not in keys:
        raise InputError(f"the {name} is one of {', '.join(map(str, keys))}, got {value!r}")
    return value
