"""Injected dependencies: settings, DB session, current user, task sender, publisher."""

from __future__ import annotations

import uuid
from typing import Annotated, Iterator

from fastapi import Depends, HTTPException, Path, Request, status
from fastapi.security import HTTPAuthorizationCredentials, HTTPBearer
from sqlalchemy.orm import Session as DBSession

from .config import Settings
from .models import Job, User
from .security import user_for_session, user_for_token

bearer = HTTPBearer(auto_error=False, description="API token from `python -m sphapi.admin create-user`")


def get_settings_dep(request: Request) -> Settings:
    return request.app.state.settings


def get_db(request: Request) -> Iterator[DBSession]:
    s = request.app.state.Session()
    try:
        yield s
    finally:
        s.close()


SettingsDep = Annotated[Settings, Depends(get_settings_dep)]
DB = Annotated[DBSession, Depends(get_db)]


def current_user(request: Request, db: DB,
                 cred: Annotated[HTTPAuthorizationCredentials | None, Depends(bearer)]) -> User:
    user = None
    if cred is not None and cred.scheme.lower() == "bearer":
        user = user_for_token(db, cred.credentials)
    if user is None and cred is None:
        user = user_for_session(db, request.cookies.get(request.app.state.settings.session_cookie))
    if user is None:
        raise HTTPException(status.HTTP_401_UNAUTHORIZED, "missing or invalid token",
                            headers={"WWW-Authenticate": "Bearer"})
    return user


CurrentUser = Annotated[User, Depends(current_user)]


def get_job(job_id: Annotated[uuid.UUID, Path(description="job id (UUID)")], db: DB, user: CurrentUser) -> Job:
    job = db.get(Job, str(job_id))
    if job is None:
        raise HTTPException(status.HTTP_404_NOT_FOUND, f"no job {job_id}")
    return job


JobDep = Annotated[Job, Depends(get_job)]


def require_owner(job: Job, user: User) -> None:
    if not (user.is_admin or job.owner == user.name):
        raise HTTPException(status.HTTP_403_FORBIDDEN, f"job {job.id} belongs to {job.owner}; only its owner or an admin may change it")


def get_sender(request: Request):
    return request.app.state.sender


def get_publisher(request: Request):
    return request.app.state.publisher
