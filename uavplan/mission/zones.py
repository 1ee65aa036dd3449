"""Reading a geofence's zones from a document: one reader for every mission file format.

A .plan (QGroundControl's ``geoFence``) and uavplan's own JSON (:mod:`.serialize`) keep the
same zones under different names: a polygon's vertices under ``polygon`` or ``vertices``, a
circle's centre and radius inside a ``circle`` object or beside its ``inclusion``, positions
as degrees or as degrees × 1e7. A :class:`ZoneLayout` names where a format keeps them; the
checks (3 or more vertices, a positive radius, a boolean inclusion) are made here, once.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from uavplan.fields import (
    Where,
    check_keys,
    expect_bool,
    expect_list,
    expect_mapping,
    expect_number,
)
from uavplan.mission.items import FenceCircle, FencePolygon

# A position reader: (the value, where it is) -> (lat_e7, lon_e7).
PointReader = Callable[[Any, Where], tuple[int, int]]


@dataclass(frozen=True)
class ZoneLayout:
    """Where one format keeps a zone's fields; ``*_keys`` None: other keys are tolerated."""

    vertices: str  # the polygon's vertex list
    circle: str | None  # the object holding a circle's centre and radius, or None: the entry
    center: str
    radius: str
    point: PointReader
    polygon_keys: tuple[str, ...] | None = None
    circle_keys: tuple[str, ...] | None = None


def read_polygons(value: Any, where: Where, layout: ZoneLayout) -> tuple[FencePolygon, ...]:
    """The polygons of the list ``value`` (at ``where``)."""
    polygons = []
    for index, raw in enumerate(expect_list(value, where)):
        place = where / index
        entry = expect_mapping(raw, place)
        if layout.polygon_keys is not None:
            check_keys(entry, layout.polygon_keys, place)
        at = place / layout.vertices
        vertices = expect_list(entry.get(layout.vertices, []), at)
        if len(vertices) < 3:
            at.fail(f"a polygon needs 3 or more vertices, got {len(vertices)}")
        polygons.append(
            FencePolygon(
                tuple(layout.point(v, at / i) for i, v in enumerate(vertices)),
                expect_bool(entry.get("inclusion", True), place / "inclusion"),
            )
        )
    return tuple(polygons)


def read_circles(value: Any, where: Where, layout: ZoneLayout) -> tuple[FenceCircle, ...]:
    """The circles of the list ``value`` (at ``where``)."""
    circles = []
    for index, raw in enumerate(expect_list(value, where)):
        place = where / index
        entry = expect_mapping(raw, place)
        if layout.circle_keys is not None:
            check_keys(entry, layout.circle_keys, place)
        body, at = entry, place
        if layout.circle is not None:
            at = place / layout.circle
            body = expect_mapping(entry.get(layout.circle), at)
        radius = expect_number(body.get(layout.radius), at / layout.radius)
        if not radius > 0:
            (at / layout.radius).fail(f"must be positive, got {radius!r}")
        circles.append(
            FenceCircle(
                layout.point(body.get(layout.center), at / layout.center),
                float(radius),
                expect_bool(entry.get("inclusion", True), place / "inclusion"),
            )
        )
    return tuple(circles)
