"""Maps from outside (docs/real-cities.md): OpenStreetMap extracts read into GeoJSON buildings.

``Scenario.from_osm(path, bbox=None, **kwargs)`` calls :func:`from_osm`; the GeoJSON reading,
projection, heights and the pick of start and target are the core's
(``Scenario.from_geojson``). Reading ``.osm.pbf`` / ``.osm`` needs the ``[osm]`` extra
(pyosmium, ``pip install drone-buildings[osm]``): one wheel, no GDAL or geopandas.
"""

from __future__ import annotations

import os
from typing import Any

from . import _core

__all__ = ["osm_geojson", "from_osm"]


def _osmium() -> Any:
    try:
        import osmium
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError("reading OpenStreetMap files needs pyosmium: pip install 'drone-buildings[osm]'") from e
    return osmium


def osm_geojson(
    path: str | os.PathLike[str],
    bbox: tuple[float, float, float, float] | None = None,
) -> dict[str, Any]:
    """The buildings of an OpenStreetMap file as a GeoJSON FeatureCollection (lon/lat).

    Every closed way and multipolygon relation tagged ``building`` that pyosmium assembles into
    an area becomes one Polygon feature per outer ring, with its inner rings (courtyards, which
    the scenario fills) and the tags ``height``, ``building:levels``, ``min_height`` and
    ``building:min_level`` as properties. ``bbox = (min_lon, min_lat, max_lon, max_lat)`` keeps
    the buildings whose every vertex lies inside it.
    """
    osmium = _osmium()
    p = os.fspath(path)
    if not os.path.exists(p):
        raise _core.ScenarioError(f"cannot read OpenStreetMap file {p!r}: no such file")
    if bbox is not None:
        bbox = tuple(float(v) for v in bbox)  # type: ignore[assignment]
        if len(bbox) != 4 or not (bbox[0] < bbox[2] and bbox[1] < bbox[3]):
            raise _core.ConfigError(f"bbox = {bbox!r} must be (min_lon, min_lat, max_lon, max_lat) with min < max")
        box = _extract_box(osmium, p)
        if box is not None and not (
            bbox[0] <= box[2] and box[0] <= bbox[2] and bbox[1] <= box[3] and box[1] <= bbox[3]
        ):
            raise _core.ConfigError(
                f"bbox = {bbox!r} lies outside the extract {p!r}, whose header bounds are "
                f"(min_lon, min_lat, max_lon, max_lat) = {box!r}; give a bbox that overlaps them"
            )
    keys = ("height", "building:levels", "min_height", "building:min_level")
    features: list[dict[str, Any]] = []
    # areas are assembled for the building ways and relations only (osmium's filter, in C++): the
    # rest of the extract never becomes a Python object
    processor = osmium.FileProcessor(p).with_areas(osmium.filter.KeyFilter("building"))
    for obj in processor:
        if not obj.is_area() or "building" not in obj.tags:
            continue
        props = {k: obj.tags.get(k) for k in keys if k in obj.tags}
        props["osm_id"] = obj.orig_id()
        props["osm_type"] = "way" if obj.from_way() else "relation"
        for outer in obj.outer_rings():
            # the box first, on osmium's node references: a building outside it (usually at its
            # first vertex) never becomes a Python list
            if bbox is not None and not all(bbox[0] <= n.lon <= bbox[2] and bbox[1] <= n.lat <= bbox[3] for n in outer):
                continue
            ring = [[n.lon, n.lat] for n in outer]
            rings = [ring] + [[[n.lon, n.lat] for n in inner] for inner in obj.inner_rings(outer)]
            features.append(
                {"type": "Feature", "properties": props, "geometry": {"type": "Polygon", "coordinates": rings}}
            )
    if bbox is not None and not features:
        raise _core.ScenarioError(
            f"no building of {p!r} lies wholly inside bbox = {bbox!r} (min_lon, min_lat, max_lon, max_lat); "
            "give a bbox around some buildings"
        )
    return {"type": "FeatureCollection", "features": features}


def _extract_box(osmium: Any, path: str) -> tuple[float, float, float, float] | None:
    """The extract's header bounding box (lon/lat), when it has a valid one."""
    try:
        reader = osmium.io.Reader(path, osmium.osm.osm_entity_bits.NOTHING)
    except Exception:
        return None
    try:
        b = reader.header().box()
        if not b.valid():
            return None
        return (b.bottom_left.lon, b.bottom_left.lat, b.top_right.lon, b.top_right.lat)
    finally:
        reader.close()


def from_osm(
    path: str | os.PathLike[str],
    bbox: tuple[float, float, float, float] | None = None,
    **kwargs: Any,
) -> _core.Scenario:
    """``Scenario.from_geojson(osm_geojson(path, bbox), **kwargs)``; invalid footprints are
    skipped unless ``skip_invalid=False`` is passed (real maps hold a few)."""
    kwargs.setdefault("skip_invalid", True)
    kwargs.setdefault("name", os.path.basename(os.fspath(path)).split(".")[0].lower())
    return _core.Scenario.from_geojson(osm_geojson(path, bbox), **kwargs)
