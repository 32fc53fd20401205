"""Helpers for clear error messages."""

from __future__ import annotations

import difflib
import os
from collections.abc import Iterable


def did_you_mean(word: str, choices: Iterable[str]) -> str:
    """' (did you mean 'x'?)' for the closest choice, or '' when none is close. Case is
    ignored in the comparison, so that 'MFM' and [TIME] find 'mfm' and 'time'."""
    folded = {c.lower(): c for c in choices}
    close = difflib.get_close_matches(word.lower(), list(folded), n=1, cutoff=0.5)
    return f" (did you mean {folded[close[0]]!r}?)" if close else ""


def unknown(kind: str, word: str, choices: Iterable[str]) -> ValueError:
    """A ValueError naming an unknown registry entry, the closest match and the valid ones."""
    choices = sorted(choices)
    return ValueError(
        f"unknown {kind} {word!r}{did_you_mean(word, choices)}; choose from {', '.join(choices)}"
    )


def describe(exc: BaseException) -> str:
    """``exc`` as one line for a user: an OSError that names its file as ``cp`` and ``cat`` do,
    'PATH: reason' (Python's str() writes "[Errno 28] No space left on device: 'PATH'"); any
    other exception as str() gives it, its whitespace runs made single spaces."""
    if isinstance(exc, OSError) and exc.strerror and exc.filename is not None:
        where = os.fsdecode(exc.filename)
        if exc.filename2 is not None:
            where += f" -> {os.fsdecode(exc.filename2)}"
        return " ".join(f"{where}: {exc.strerror}".split())
    return " ".join(str(exc).split())
