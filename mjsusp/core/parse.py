"""Numbers as users write them, in road files and on the command line (kept free of heavy imports).

Python's ``float()`` also takes ``1_0`` (as 10) and non-ASCII digits such as ``١٠``; a road file or an option
holding them is far more likely a typing slip than a number, so they are refused.
"""

from __future__ import annotations

import re

#: A plain decimal number: digits, a point, an exponent; and inf or nan, which the callers refuse as such.
PLAIN_NUMBER = re.compile(r"[+-]?(?:(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?|inf(?:inity)?|nan)", re.ASCII | re.IGNORECASE)


def plain_float(text: str) -> float:
    """``text`` as a float where it is a plain decimal number (surrounding blanks allowed), else ValueError."""
    stripped = text.strip()
    if not PLAIN_NUMBER.fullmatch(stripped):
        raise ValueError(f"{text!r} is not a number")
    return float(stripped)
