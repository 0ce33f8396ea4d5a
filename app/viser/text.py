"""Text for the panels: how numbers and specs read on screen."""

from __future__ import annotations

import html
import re

_NUMBER = re.compile(r"\d+\.\d{5,}")


def short_spec(spec: str) -> str:
    """A spec for reading: numbers to 4 decimals (the stored spec keeps every digit)."""
    return _NUMBER.sub(lambda m: f"{float(m.group()):.4f}", spec)


# markdown's inline punctuation (user text never starts a line here, so the block
# markers . - + that count only there are left as they are)
_MD_PUNCT = re.compile(r"([\\`*_{}\[\]()#!|~])")
_CONTROL = re.compile(r"[\x00-\x1f\x7f]+")


def user_text(value: object, limit: int = 200) -> str:
    """Any string a user or a file supplied (record, file, participant, design and shaper
    names, notes, errors that echo input), made literal for a viser markdown or HTML
    element: viser renders raw HTML there, on every open page. Control characters become
    spaces, markdown punctuation is backslash-escaped and HTML is escaped (in that order:
    the entities html.escape writes must stay whole), and it is cut at `limit` characters.
    Never put the result in a code span (`...`): escapes are not read there."""
    text = _CONTROL.sub(" ", str(value))
    if len(text) > limit:
        text = text[: limit - 1] + "\u2026"
    return html.escape(_MD_PUNCT.sub(r"\\\1", text), quote=True)


_CODE_SAFE = re.compile(r"[\w.:,@=*+\-/ %]*")


def user_code(value: object, limit: int = 200) -> str:
    """A spec or name shown in monospace when it is made of spec characters only (letters,
    digits, . : , @ = * + - / % and spaces); anything else is shown as user_text."""
    text = str(value)
    if len(text) <= limit and _CODE_SAFE.fullmatch(text):
        return f"`{text}`"
    return user_text(text, limit)
