"""How deep a JSON text nests, read without parsing it (parsing a deeply nested text
overflows Python's recursion limit: a RecursionError, not a 4xx). No dualhoist body or
message nests more than a few levels; MAX_DEPTH leaves room for any legitimate one."""

from __future__ import annotations

MAX_DEPTH = 32


def too_deep(text: bytes | str, limit: int = MAX_DEPTH) -> str | None:
    """None if the JSON text nests at most `limit` deep, else the top-level key under
    which it goes too deep ("" when that is the top level itself)."""
    data = text.encode("utf-8", "surrogatepass") if isinstance(text, str) else text
    depth, in_str, esc = 0, False, False
    key, last_str, start = "", b"", 0
    for i, b in enumerate(data):
        if in_str:
            if esc:
                esc = False
            elif b == 0x5C:  # backslash
                esc = True
            elif b == 0x22:  # closing quote
                in_str = False
                last_str = data[start:i]
        elif b == 0x22:
            in_str, start = True, i + 1
        elif b == 0x3A and depth == 1:  # ':' after a top-level key
            key = last_str.decode("utf-8", "replace")
        elif b in (0x5B, 0x7B):  # [ {
            depth += 1
            if depth > limit:
                return key
        elif b in (0x5D, 0x7D):
            depth -= 1
    return None
