"""Who a page is for, read from the path it was opened at.

`/participant` (the page a study's participant drives from) shows the scene and the
pendant alone; any other path is the experimenter's page with every tab. Viser builds its
websocket address from the page's address without the query, so a path (not
`?role=`) is what reaches the server: the access gate (app/viser/origin_gate.py) serves
viser's page at `/participant` too, and notes the role of each websocket in a context
variable. The websocket's handler runs in the handshake's task, and every task it starts
copies that context, so the page's connect callback reads its own connection's role.
"""

from __future__ import annotations

from contextvars import ContextVar

PARTICIPANT_PATH = "/participant"
EXPERIMENTER, PARTICIPANT = "experimenter", "participant"

page_role: ContextVar[str] = ContextVar("dualhoist_page_role", default=EXPERIMENTER)


def route(path: str) -> tuple[str, str]:
    """(the role, the path viser serves) of a request path (with or without a query)."""
    where, mark, query = path.partition("?")
    if where == PARTICIPANT_PATH or where.startswith(PARTICIPANT_PATH + "/"):
        rest = where[len(PARTICIPANT_PATH) :] or "/"
        return PARTICIPANT, rest + mark + query
    return EXPERIMENTER, path
