"""WS /api/stream: snapshots out (~30 Hz), pendant presses and releases in.

Messages in: {"type": "press"|"release"|"step", "axis", "direction", "unit"},
{"type": "estop"}, {"type": "reset"}. A dropped connection releases its holds.
"""

from __future__ import annotations

import asyncio
import itertools

from fastapi import APIRouter, WebSocket, WebSocketDisconnect

from app.live.runtime import SNAPSHOT_HZ

router = APIRouter(tags=["stream"])
_ids = itertools.count(1)


async def _handle(ws: WebSocket, rt, source: str) -> None:
    while True:
        msg = await ws.receive_json()
        if not isinstance(msg, dict):
            await ws.send_json({"type": "error", "msg": "messages are JSON objects"})
            continue
        kind = msg.get("type")
        try:
            if kind == "press":
                rt.pendant.press(
                    msg.get("axis"), msg.get("direction"), msg.get("unit", "both"), source
                )
            elif kind == "release":
                rt.pendant.release(msg.get("axis"), msg.get("unit", "both"), source)
            elif kind == "step":
                rt.pendant.step(
                    msg.get("axis"), msg.get("direction"), msg.get("unit", "both"), source
                )
            elif kind == "estop":
                rt.pendant.emergency_stop(source)
            elif kind == "reset":
                rt.pendant.reset(source)
            elif kind == "ping":
                await ws.send_json({"type": "pong"})
            else:
                await ws.send_json({"type": "error", "msg": f"unknown message type {kind!r}"})
        except ValueError as exc:
            await ws.send_json({"type": "error", "msg": str(exc)})


async def _pump(ws: WebSocket, rt) -> None:
    last = -1
    while True:
        seq = rt.snapshot_seq
        if seq != last:
            last = seq
            # one JSON text per snapshot for every client (not one encoding each)
            await ws.send_text('{"type": "snapshot", "data": ' + rt.snapshot().json + "}")
        await asyncio.sleep(1.0 / SNAPSHOT_HZ)


@router.websocket("/api/stream")
async def stream(ws: WebSocket) -> None:
    rt = ws.app.state.runtime
    await ws.accept()
    source = f"ws:{next(_ids)}"
    tasks = [asyncio.create_task(_handle(ws, rt, source)), asyncio.create_task(_pump(ws, rt))]
    try:
        done, pending = await asyncio.wait(tasks, return_when=asyncio.FIRST_EXCEPTION)
        for t in pending:
            t.cancel()
        for t in done:
            exc = t.exception()
            if exc and not isinstance(exc, WebSocketDisconnect):
                raise exc
    except WebSocketDisconnect:
        pass
    finally:
        for t in tasks:
            t.cancel()
        rt.pendant.disconnect(source)  # dead man: a lost page stops its motions
