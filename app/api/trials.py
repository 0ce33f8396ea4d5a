"""/api/trials, /api/studies: stored trials, their events, statistics, CSV export."""

from __future__ import annotations

import io

from fastapi import APIRouter, HTTPException
from fastapi.responses import PlainTextResponse

from app.api.deps import RowId, StudyFilter
from app.api.design import StoreDep
from app.study.export import write_csv
from app.study.stats import study_statistics

router = APIRouter(tags=["trials"])


@router.get("/api/trials")
def list_trials(store: StoreDep, study: StudyFilter = None) -> dict:
    return {"trials": store.trials(study)}


@router.get("/api/trials/{trial_id}/events")
def trial_events(trial_id: RowId, store: StoreDep) -> dict:
    return {"trial_id": trial_id, "events": store.events(trial_id)}


@router.get("/api/export/trials.csv", response_class=PlainTextResponse)
def trials_csv(store: StoreDep, study: StudyFilter = None) -> str:
    buf = io.StringIO()
    write_csv(buf, store.trials(study))
    return buf.getvalue()


@router.get("/api/export/events.csv", response_class=PlainTextResponse)
def events_csv(store: StoreDep, study: StudyFilter = None) -> str:
    ids = None if study is None else {t["id"] for t in store.trials(study)}
    buf = io.StringIO()
    write_csv(buf, [e for e in store.events() if ids is None or e["trial_id"] in ids])
    return buf.getvalue()


@router.get("/api/studies")
def list_studies(store: StoreDep) -> dict:
    return {"studies": store.studies()}


@router.get("/api/studies/{study_id}/stats")
def stats(study_id: RowId, store: StoreDep) -> dict:
    trials = store.trials(study_id)
    if not trials:
        raise HTTPException(404, detail=f"no trials in study {study_id}")
    from app.infra.jsonsafe import json_safe

    return json_safe(study_statistics(trials))
