"""The REST API under ``/api``: one router per resource family."""

from __future__ import annotations

from fastapi import APIRouter

from app.api import (
    demos,
    experiments,
    jobs,
    models,
    recordings,
    runs,
    sessions,
    system,
    teach,
)

ROUTERS: tuple[APIRouter, ...] = (
    system.router,
    sessions.router,
    teach.router,
    recordings.router,
    demos.router,
    models.router,
    runs.router,
    experiments.router,
    jobs.router,
)

__all__ = ["ROUTERS"]
