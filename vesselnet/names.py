"""Names are data, never paths or markup.

Every name a user gives (the network's, a vessel id, a node, a probe, a lumped
compartment or element, a sweep variant) follows one rule, NAME_RULE, checked when a
network is loaded (by the schema, network/schema.py) and when a results folder is read
back (run/results.py): ASCII letters, digits, spaces and ``_ - . ( ) [ ] = +``, at most
MAX_LENGTH characters, starting with a letter, a digit or ``_`` and not ending in a space.
So a name cannot climb out of a folder (no ``/``, ``\\`` or leading ``.``), cannot open
markup (no ``<``, ``>``, ``&``, quotes), cannot split a CSV column (no ``,``) or a results
column's header (no ``@`` or ``:``, which separate its parts), cannot start a spreadsheet
formula (no leading ``=``, ``+``, ``-``, ``@``), holds no control character or look-alike
letter from another alphabet, and no ``$`` that matplotlib would read as mathematics.

The writers escape for their format all the same (the results page, app/page.py), and a
folder name is always a slug of the name (:func:`slug`) under a folder the user chose.
"""
from __future__ import annotations

import re

MAX_LENGTH = 100
NAME_PATTERN = r"^[A-Za-z0-9_][A-Za-z0-9_ .()\[\]=+-]{0,%d}(?<! )\Z" % (MAX_LENGTH - 1)
NAME_RULE = (f"a name is 1 to {MAX_LENGTH} ASCII letters, digits, spaces and _ - . ( ) [ ] = +"
             f" starting with a letter, a digit or _ and not ending in a space")
_NAME = re.compile(NAME_PATTERN)
_SLUG_DROP = re.compile(r"[^A-Za-z0-9_.-]+")


def is_name(value) -> bool:
    """True for a string that follows NAME_RULE (integers, which node names may be, too)."""
    if isinstance(value, bool):
        return False
    if isinstance(value, int):
        return True
    return isinstance(value, str) and _NAME.match(value) is not None


def suffixed(name, suffix: str) -> str:
    """A valid name (NAME_RULE) `name` + `suffix` for a derived network: the name cut so
    that the two fit in MAX_LENGTH, without a space at the cut."""
    stem = str(name)[:MAX_LENGTH - len(suffix)].rstrip(" ")
    return stem + suffix


def shown(value, limit: int = 60) -> str:
    """A value for a one-line message: its repr (control characters escaped), cut to
    `limit` characters with the full length said."""
    text = repr(value)
    if len(text) > limit:
        n = len(value) if isinstance(value, str) else len(text)
        text = f"{text[:limit]}... ({n} characters)"
    return text


def check_name(value, what: str) -> None:
    """ValueError naming `what` (e.g. "vessels[3].id") unless `value` follows NAME_RULE."""
    if not is_name(value):
        raise ValueError(f"{what}: {shown(value)} is not a valid name ({NAME_RULE})")


def slug(name, default: str = "network") -> str:
    """A folder or file name made of `name`: runs of characters other than letters,
    digits and ``_ . -`` become one ``_``, leading dots go (no hidden or ``..`` names),
    at most MAX_LENGTH characters; `default` when nothing is left."""
    text = _SLUG_DROP.sub("_", str(name)).lstrip("._")[:MAX_LENGTH].rstrip("_")
    return text or default
