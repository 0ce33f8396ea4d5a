"""One move path: `dualhoist move --json` and POST /api/moves give the same JSON for
the same move (nominal crane), and refuse the same things with the same message."""

from __future__ import annotations

import json

import pytest
from fastapi.testclient import TestClient

from app.api import create_app
from app.cli import main
from app.infra.storage import Store
from app.live.runtime import Runtime

MOVES = [
    {"bridge": 1.2},
    {"trolley": 0.4},
    {"trolley": 0.6, "pause": 0.5, "bridge": 0.9},
    {"bridge": 0.4, "bridge_shaper": "zv:0.3842,0.4538,0.7959"},
    {"trolley": 0.8, "trolley_shaper": "zvd:0.407"},
    {"bridge": 1.0, "bridge_shaper": "follow"},
    {"bridge": 1.2, "hoist_to": 0.9, "bridge_shaper": "follow"},
    {"hoist_to": 1.0},  # hoist-only: both accept it
    {"bridge": -0.8, "hoist_to_1": 1.2},
    {"trolley": -0.5, "trolley_shaper": "ei:0.407:vtol=0.05", "duration": 30},
]


def argv(move: dict) -> list[str]:
    out = ["move", "--json"]
    for k, v in move.items():
        out += [f"--{k.replace('_', '-')}", str(v)]
    if "duration" not in move:
        out += ["--duration", "20"]
    return out


@pytest.fixture(scope="module")
def client(tmp_path_factory):
    with TestClient(create_app(Runtime(), store=Store(tmp_path_factory.mktemp("m")))) as c:
        yield c


@pytest.mark.parametrize("move", MOVES, ids=[json.dumps(m) for m in MOVES])
def test_rest_and_cli_give_identical_json(move, client, capsys):
    assert main(argv(move)) == 0
    cli = json.loads(capsys.readouterr().out)
    r = client.post("/api/moves", json={"duration": 20, **move})
    assert r.status_code == 200, r.text
    assert r.json() == cli


@pytest.mark.parametrize(
    "move, field",
    [({}, "bridge"), ({"bridge": 1.0, "bridge_shaper": "follow:nope"}, "bridge_shaper")],
)
def test_both_refuse_with_the_same_message(move, field, client, capsys):
    with pytest.raises(SystemExit) as stop:
        main(argv(move))
    assert stop.value.code == 2
    line = capsys.readouterr().err.strip()
    r = client.post("/api/moves", json=move)
    assert r.status_code == 422
    (err,) = r.json()["detail"]
    assert err["loc"] == ["body", field]
    assert line == f"dualhoist: error: {' '.join(err['msg'].split())}"
