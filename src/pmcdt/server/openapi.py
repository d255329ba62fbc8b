"""The OpenAPI 3.0 document of the server (``/api``), written for its actual routes."""

from __future__ import annotations

from typing import Any

from ..codec import MEDIA_TYPE
from .features import DEFAULT_LIMIT, MAX_LIMIT

OPENAPI_MEDIA_TYPE = "application/vnd.oai.openapi+json;version=3.0"


def _json(schema_ref: str, description: str, media: str = "application/json") -> dict:
    return {"description": description,
            "content": {media: {"schema": {"$ref": f"#/components/schemas/{schema_ref}"}}}}


def openapi_document(base_url: str, collection_ids: list[str], version: str,
                     html: bool = False) -> dict[str, Any]:
    """The OpenAPI 3.0 description of every route.

    Examples
    --------
    >>> doc = openapi_document("http://localhost:8000", ["counties"], "0.1.0")
    >>> doc["openapi"], sorted(doc["paths"])[:2]
    ('3.0.3', ['/', '/api'])
    """
    errors = {"400": {"$ref": "#/components/responses/Error"},
              "500": {"$ref": "#/components/responses/Error"}}
    not_found = {"404": {"$ref": "#/components/responses/Error"}}
    cid = {"$ref": "#/components/parameters/collectionId"}
    f_json = {"$ref": "#/components/parameters/f"}
    f_landing = {"name": "f", "in": "query", "required": False,
                 "schema": {"type": "string", "enum": ["json", "html"] if html else ["json"]}}
    paths = {
        "/": {"get": {"summary": "Landing page", "operationId": "getLandingPage",
                      "tags": ["Capabilities"], "parameters": [f_landing],
                      "responses": {"200": _json("LandingPage", "The landing page"), **errors}}},
        "/api": {"get": {"summary": "This OpenAPI document", "operationId": "getAPI",
                         "tags": ["Capabilities"],
                         "responses": {"200": {"description": "The API definition",
                                               "content": {OPENAPI_MEDIA_TYPE: {
                                                   "schema": {"type": "object"}}}}}}},
        "/conformance": {"get": {"summary": "Conformance classes implemented",
                                 "operationId": "getConformance", "tags": ["Capabilities"],
                                 "parameters": [f_json],
                                 "responses": {"200": _json("Conformance", "Conformance"),
                                               **errors}}},
        "/collections": {"get": {"summary": "The feature collections",
                                 "operationId": "getCollections", "tags": ["Capabilities"],
                                 "parameters": [f_json],
                                 "responses": {"200": _json("Collections", "The collections"),
                                               **errors}}},
        "/collections/{collectionId}": {"get": {
            "summary": "One collection", "operationId": "describeCollection",
            "tags": ["Capabilities"], "parameters": [cid, f_json],
            "responses": {"200": _json("Collection", "The collection"), **errors,
                          **not_found}}},
        "/collections/{collectionId}/items": {"get": {
            "summary": "Features of a collection (GeoJSON), or its map clipped to bbox "
                       f"({MEDIA_TYPE}, by Accept or f=pmcdt)",
            "description": "Features whose geometry intersects `bbox`, in source order. "
                           "Other query parameters named like a property filter on equality "
                           "of its text. `datetime` is accepted and ignored: the collections "
                           "have no temporal extent.",
            "operationId": "getFeatures", "tags": ["Data"],
            "parameters": [cid, {"$ref": "#/components/parameters/bbox"},
                           {"$ref": "#/components/parameters/limit"},
                           {"$ref": "#/components/parameters/offset"},
                           {"$ref": "#/components/parameters/datetime"},
                           {"$ref": "#/components/parameters/fItems"},
                           {"$ref": "#/components/parameters/profile"}],
            "responses": {"200": {
                "description": "The features",
                "content": {"application/geo+json": {
                    "schema": {"$ref": "#/components/schemas/FeatureCollection"}},
                    MEDIA_TYPE: {"schema": {"type": "string", "format": "binary"}}}},
                "204": {"description": "pmcdt requested and no feature lies in bbox"},
                "304": {"description": "Not modified (If-None-Match)"},
                **errors, **not_found}}},
        "/collections/{collectionId}/items/{featureId}": {"get": {
            "summary": "One feature", "operationId": "getFeature", "tags": ["Data"],
            "parameters": [cid, {"$ref": "#/components/parameters/featureId"}, f_json],
            "responses": {"200": _json("Feature", "The feature", "application/geo+json"),
                          **errors, **not_found}}},
        "/collections/{collectionId}/map": {"get": {
            "summary": "The collection's map clipped to bbox as a pmcdt stream",
            "description": "The bbox frame becomes map edges. Cached; strong ETag, "
                           "If-None-Match gives 304.",
            "operationId": "getMap", "tags": ["Data"],
            "parameters": [cid, {"$ref": "#/components/parameters/bbox"},
                           {"$ref": "#/components/parameters/fMap"},
                           {"$ref": "#/components/parameters/profile"}],
            "responses": {"200": {"description": "The stream", "content": {MEDIA_TYPE: {
                "schema": {"type": "string", "format": "binary"}}}},
                "204": {"description": "No feature lies in bbox"},
                "304": {"description": "Not modified (If-None-Match)"},
                **errors, **not_found}}},
    }
    link = {"type": "object", "required": ["href", "rel"],
            "properties": {"href": {"type": "string"}, "rel": {"type": "string"},
                           "type": {"type": "string"}, "title": {"type": "string"}}}
    links = {"type": "array", "items": {"$ref": "#/components/schemas/Link"}}
    obj = {"type": "object"}
    schemas = {
        "Link": link,
        "LandingPage": {"type": "object", "required": ["links"],
                        "properties": {"title": {"type": "string"},
                                       "description": {"type": "string"}, "links": links}},
        "Conformance": {"type": "object", "required": ["conformsTo"],
                        "properties": {"conformsTo": {"type": "array",
                                                      "items": {"type": "string"}}}},
        "Collection": {"type": "object", "required": ["id", "links"],
                       "properties": {"id": {"type": "string"}, "title": {"type": "string"},
                                      "description": {"type": "string"}, "links": links,
                                      "extent": obj, "itemType": {"type": "string"},
                                      "crs": {"type": "array", "items": {"type": "string"}},
                                      "storageCrs": {"type": "string"}}},
        "Collections": {"type": "object", "required": ["links", "collections"],
                        "properties": {"links": links, "collections": {
                            "type": "array",
                            "items": {"$ref": "#/components/schemas/Collection"}}}},
        "Feature": {"type": "object", "required": ["type", "geometry", "properties"],
                    "properties": {"type": {"type": "string", "enum": ["Feature"]},
                                   "id": {"oneOf": [{"type": "string"}, {"type": "integer"}]},
                                   "geometry": {"type": "object", "nullable": True},
                                   "properties": {"type": "object", "nullable": True},
                                   "links": links}},
        "FeatureCollection": {"type": "object", "required": ["type", "features"],
                              "properties": {
                                  "type": {"type": "string", "enum": ["FeatureCollection"]},
                                  "features": {"type": "array",
                                               "items": {"$ref": "#/components/schemas/Feature"}},
                                  "links": links,
                                  "timeStamp": {"type": "string", "format": "date-time"},
                                  "numberMatched": {"type": "integer", "minimum": 0},
                                  "numberReturned": {"type": "integer", "minimum": 0}}},
        "Error": {"type": "object", "required": ["code", "description"],
                  "properties": {"code": {"type": "string"},
                                 "description": {"type": "string"}}},
    }
    parameters = {
        "collectionId": {"name": "collectionId", "in": "path", "required": True,
                         "schema": {"type": "string", "enum": list(collection_ids)}},
        "featureId": {"name": "featureId", "in": "path", "required": True,
                      "schema": {"type": "string"}},
        "bbox": {"name": "bbox", "in": "query", "required": False, "style": "form",
                 "explode": False,
                 "description": "minx,miny,maxx,maxy (or 6 numbers with heights) in CRS84",
                 "schema": {"type": "array", "minItems": 4, "maxItems": 6,
                            "items": {"type": "number"}}},
        "limit": {"name": "limit", "in": "query", "required": False, "style": "form",
                  "explode": False,
                  "description": f"Page size; values above {MAX_LIMIT} are clamped",
                  "schema": {"type": "integer", "minimum": 1, "maximum": MAX_LIMIT,
                             "default": DEFAULT_LIMIT}},
        "offset": {"name": "offset", "in": "query", "required": False,
                   "schema": {"type": "integer", "minimum": 0, "default": 0}},
        "datetime": {"name": "datetime", "in": "query", "required": False,
                     "schema": {"type": "string"}},
        "f": {"name": "f", "in": "query", "required": False,
              "schema": {"type": "string", "enum": ["json"]}},
        "fItems": {"name": "f", "in": "query", "required": False,
                   "schema": {"type": "string", "enum": ["json", "geojson", "pmcdt"]}},
        "fMap": {"name": "f", "in": "query", "required": False,
                 "schema": {"type": "string", "enum": ["pmcdt"]}},
        "profile": {"name": "profile", "in": "query", "required": False,
                    "description": "pmcdt stream profile",
                    "schema": {"type": "string", "enum": ["compact", "paper"],
                               "default": "compact"}},
    }
    return {
        "openapi": "3.0.3",
        "info": {"title": "pmcdt map server", "version": version,
                 "description": "OGC API - Features (Part 1: Core, GeoJSON, OpenAPI 3.0) "
                                "with planar maps as pmcdt streams "
                                "(conforming Delaunay triangulations)."},
        "servers": [{"url": base_url}],
        "tags": [{"name": "Capabilities"}, {"name": "Data"}],
        "paths": paths,
        "components": {"schemas": schemas, "parameters": parameters,
                       "responses": {"Error": _json("Error", "An error")}},
    }
