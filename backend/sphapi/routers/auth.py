"""Browser sessions: exchange a token for an HttpOnly SameSite=Lax cookie (EventSource sends no headers)."""

from __future__ import annotations

from fastapi import APIRouter, HTTPException, Request, Response

from ..deps import DB, CurrentUser, SettingsDep, check_same_origin
from ..schemas import Me, SessionIn
from ..security import create_session, end_session, user_for_token

router = APIRouter(prefix="/auth", tags=["auth"])


@router.post("/session", response_model=Me, summary="Log in: token in the body, session cookie out",
             responses={401: {"description": "invalid token"}})
def login(body: SessionIn, response: Response, db: DB, settings: SettingsDep):
    user = user_for_token(db, body.token)
    if user is None:
        raise HTTPException(401, "invalid token", headers={"WWW-Authenticate": "Bearer"})
    sid = create_session(db, user, settings.session_ttl_seconds)
    response.set_cookie(settings.session_cookie, sid, max_age=settings.session_ttl_seconds, httponly=True,
                        samesite="lax", secure=settings.cookie_secure, path="/")
    return {"name": user.name, "is_admin": user.is_admin}


@router.delete("/session", status_code=204, summary="Log out")
def logout(request: Request, db: DB, settings: SettingsDep):
    if request.cookies.get(settings.session_cookie):
        check_same_origin(request)
    end_session(db, request.cookies.get(settings.session_cookie))
    resp = Response(status_code=204)
    resp.delete_cookie(settings.session_cookie, path="/")
    return resp


@router.get("/me", response_model=Me, summary="Who am I")
def me(user: CurrentUser):
    return {"name": user.name, "is_admin": user.is_admin}
