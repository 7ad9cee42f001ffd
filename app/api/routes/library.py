"""Routes of profiles, vehicles and tracks."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from fastapi import APIRouter, File, Form, Header, Request, Response, UploadFile

from app.api.common import (
    STANDARD,
    PageSize,
    PageToken,
    StrictJSONRoute,
    idempotent_create,
    json_with_etag,
    problems,
)
from app.api.deps import OwnerDep, SessionDep
from app.problems import validation
from app.schemas import (
    Page,
    ProfileCreate,
    ProfilePublic,
    TrackCreate,
    TrackPublic,
    VehicleCreate,
    VehiclePublic,
)
from app.services import library

router = APIRouter(prefix="/api/v1", route_class=StrictJSONRoute)

IfMatch = Annotated[str | None, Header(description="ETag the client last read (412 if stale).")]
ETAG_HEADER: dict[str, Any] = {
    "ETag": {"description": "Strong ETag of the representation.", "schema": {"type": "string"}}
}
CREATED: dict[int | str, dict[str, Any]] = {
    201: {
        "description": "Created.",
        "headers": {
            "Location": {"description": "URL of the new resource.", "schema": {"type": "string"}},
            **ETAG_HEADER,
        },
    }
}
REPLACED: dict[int | str, dict[str, Any]] = {
    200: {"description": "Replaced.", "headers": ETAG_HEADER}
}
READ: dict[int | str, dict[str, Any]] = {
    200: {"description": "The resource.", "headers": ETAG_HEADER},
    304: {"description": "Not modified (If-None-Match matched)."},
}


# ---------------------------------------------------------------- profiles
@router.get(
    "/profiles",
    tags=["profiles"],
    response_model=Page[ProfilePublic],
    responses=problems(*STANDARD),
)
def list_profiles(
    session: SessionDep, owner: OwnerDep, page_size: PageSize = None, page_token: PageToken = None
) -> Page[ProfilePublic]:
    """List built-in profiles (first page, read-only) and your profiles."""
    return library.list_profiles(session, owner, page_size, page_token)


@router.post(
    "/profiles",
    tags=["profiles"],
    status_code=201,
    response_model=ProfilePublic,
    responses={**CREATED, **problems(*STANDARD)},
)
def create_profile(
    request: Request, body: ProfileCreate, session: SessionDep, owner: OwnerDep
) -> Response:
    """Store a wheel or rail profile given as points [mm]."""

    def create() -> tuple[ProfilePublic, str, dict[str, str]]:
        public, etag = library.create_profile(session, owner, body)
        return public, f"/api/v1/profiles/{public.id}", {"ETag": etag}

    return idempotent_create(
        request, session, owner, body.model_dump(mode="json"), create, status_code=201
    )


@router.post(
    "/profiles:upload",
    tags=["profiles"],
    status_code=201,
    response_model=ProfilePublic,
    responses={**CREATED, **problems(*STANDARD)},
)
def upload_profile(
    request: Request,
    session: SessionDep,
    owner: OwnerDep,
    file: Annotated[UploadFile, File(description="CSV (y,z), JSON or SIMPACK .prw/.prr text.")],
    name: Annotated[str, Form(min_length=1, max_length=200, description="Label.")],
    kind: Annotated[Literal["wheel", "rail"], Form(description="Wheel or rail profile.")],
    format: Annotated[
        Literal["csv", "json", "simpack"] | None,
        Form(description="File format; null: from the file name's extension."),
    ] = None,
) -> Response:
    """Upload a profile file; it is parsed in memory, never executed or stored as a file."""
    content = file.file.read()
    chosen = format
    if chosen is None:
        suffix = (file.filename or "").rsplit(".", 1)[-1].lower()
        chosen = {
            "csv": "csv",
            "json": "json",
            "prw": "simpack",
            "prr": "simpack",
            "txt": "simpack",
        }.get(suffix)  # type: ignore[assignment]
        if chosen is None:
            raise validation("format", "give format=csv|json|simpack or a .csv/.json/.prw name")
    points = library.parse_profile_upload(content, chosen)
    body = ProfileCreate.model_construct(name=name, kind=kind, points=points)

    def create() -> tuple[ProfilePublic, str, dict[str, str]]:
        public, etag = library.create_profile(session, owner, body, source_format=chosen)
        return public, f"/api/v1/profiles/{public.id}", {"ETag": etag}

    fingerprint = {"name": name, "kind": kind, "points": points}
    return idempotent_create(request, session, owner, fingerprint, create, status_code=201)


@router.get(
    "/profiles/{profile_id}",
    tags=["profiles"],
    response_model=ProfilePublic,
    responses={**READ, **problems(404, *STANDARD)},
)
def get_profile(
    request: Request, profile_id: str, session: SessionDep, owner: OwnerDep
) -> Response:
    """Read a profile (built-in ids start with ``builtin:``); Sd/Sh/qR for wheels."""
    public, etag = library.get_profile(session, owner, profile_id)
    return json_with_etag(request, public, etag)


@router.delete(
    "/profiles/{profile_id}",
    tags=["profiles"],
    status_code=204,
    responses=problems(404, 405, 409, *STANDARD),
)
def delete_profile(profile_id: str, session: SessionDep, owner: OwnerDep) -> Response:
    """Delete a profile no job has used."""
    library.delete_profile(session, owner, profile_id)
    return Response(status_code=204)


# ---------------------------------------------------------------- vehicles
@router.get(
    "/vehicles",
    tags=["vehicles"],
    response_model=Page[VehiclePublic],
    responses=problems(*STANDARD),
)
def list_vehicles(
    session: SessionDep, owner: OwnerDep, page_size: PageSize = None, page_token: PageToken = None
) -> Page[VehiclePublic]:
    """List your vehicles."""
    return library.list_vehicles(session, owner, page_size, page_token)


@router.post(
    "/vehicles",
    tags=["vehicles"],
    status_code=201,
    response_model=VehiclePublic,
    responses={**CREATED, **problems(*STANDARD)},
)
def create_vehicle(
    request: Request, body: VehicleCreate, session: SessionDep, owner: OwnerDep
) -> Response:
    """Store a vehicle: a preset name or parameters."""

    def create() -> tuple[VehiclePublic, str, dict[str, str]]:
        public, etag = library.create_vehicle(session, owner, body)
        return public, f"/api/v1/vehicles/{public.id}", {"ETag": etag}

    return idempotent_create(
        request, session, owner, body.model_dump(mode="json"), create, status_code=201
    )


@router.get(
    "/vehicles/{vehicle_id}",
    tags=["vehicles"],
    response_model=VehiclePublic,
    responses={**READ, **problems(404, *STANDARD)},
)
def get_vehicle(
    request: Request, vehicle_id: str, session: SessionDep, owner: OwnerDep
) -> Response:
    """Read a vehicle."""
    public, etag = library.get_vehicle(session, owner, vehicle_id)
    return json_with_etag(request, public, etag)


@router.put(
    "/vehicles/{vehicle_id}",
    tags=["vehicles"],
    response_model=VehiclePublic,
    responses={
        200: {"description": "Replaced.", "headers": ETAG_HEADER},
        **problems(404, 409, 412, *STANDARD),
    },
)
def replace_vehicle(
    request: Request,
    vehicle_id: str,
    body: VehicleCreate,
    session: SessionDep,
    owner: OwnerDep,
    if_match: IfMatch = None,
) -> Response:
    """Replace a vehicle that no job has used (409 once used: create a new one)."""
    public, etag = library.replace_vehicle(session, owner, vehicle_id, body, if_match)
    return json_with_etag(request, public, etag)


# ---------------------------------------------------------------- tracks
@router.get(
    "/tracks", tags=["tracks"], response_model=Page[TrackPublic], responses=problems(*STANDARD)
)
def list_tracks(
    session: SessionDep, owner: OwnerDep, page_size: PageSize = None, page_token: PageToken = None
) -> Page[TrackPublic]:
    """List your mission tracks."""
    return library.list_tracks(session, owner, page_size, page_token)


@router.post(
    "/tracks",
    tags=["tracks"],
    status_code=201,
    response_model=TrackPublic,
    responses={**CREATED, **problems(*STANDARD)},
)
def create_track(
    request: Request, body: TrackCreate, session: SessionDep, owner: OwnerDep
) -> Response:
    """Store a mission track (sections as in Braghin et al. 2006, Table 3)."""

    def create() -> tuple[TrackPublic, str, dict[str, str]]:
        public, etag = library.create_track(session, owner, body)
        return public, f"/api/v1/tracks/{public.id}", {"ETag": etag}

    return idempotent_create(
        request, session, owner, body.model_dump(mode="json"), create, status_code=201
    )


@router.get(
    "/tracks/{track_id}",
    tags=["tracks"],
    response_model=TrackPublic,
    responses={**READ, **problems(404, *STANDARD)},
)
def get_track(request: Request, track_id: str, session: SessionDep, owner: OwnerDep) -> Response:
    """Read a mission track."""
    public, etag = library.get_track(session, owner, track_id)
    return json_with_etag(request, public, etag)


@router.put(
    "/tracks/{track_id}",
    tags=["tracks"],
    response_model=TrackPublic,
    responses={
        200: {"description": "Replaced.", "headers": ETAG_HEADER},
        **problems(404, 409, 412, *STANDARD),
    },
)
def replace_track(
    request: Request,
    track_id: str,
    body: TrackCreate,
    session: SessionDep,
    owner: OwnerDep,
    if_match: IfMatch = None,
) -> Response:
    """Replace a track that no job has used (409 once used: create a new one)."""
    public, etag = library.replace_track(session, owner, track_id, body, if_match)
    return json_with_etag(request, public, etag)
