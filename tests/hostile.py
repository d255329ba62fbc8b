"""Hostile streams: valid containers (every checksum recomputed) whose sections lie.

Each case is a stream a server could send; both decoders must reject it naming the same
section, without allocating more than its length justifies and in time linear in it.
`cases()` builds them from two small streams (compact and paper profile).
"""

from __future__ import annotations

import json
import struct
import zlib

from test_codec import make_map

from pmcdt.codec import encode
from pmcdt.codec import stream as S
from pmcdt.codec.container import pack, unpack

#: The decoders' inflation limit in these tests (`decode(..., max_inflated=LIMIT)`).
LIMIT = 1 << 22


def base(profile: str) -> bytes:
    return encode(make_map(9, n=30, span=50), profile)


def sections(data: bytes) -> dict[str, bytes]:
    s = unpack(data)
    del s["END "]
    return s


def with_header(data: bytes, version: tuple[int, int] | None = None, **counts) -> bytes:
    s = sections(data)
    h = S.read_header(s["HEAD"])
    h["counts"].update(counts)
    s["HEAD"] = S._write_header(h)
    return pack(s) if version is None else pack(s, version)


def raw_header(data: bytes, grid=None, crs: bytes | None = None, counts: bytes | None = None
               ) -> bytes:
    """HEAD rebuilt from raw parts (to write what the encoder never would)."""
    s = sections(data)
    h = S.read_header(s["HEAD"])
    g = grid if grid is not None else (*h["grid"]["origin"], *h["grid"]["scale"])
    c = (b"\0" if h["grid"]["crs"] is None else S._varint(len(h["grid"]["crs"]) + 1)
         + h["grid"]["crs"].encode()) if crs is None else crs
    n = (b"".join(S._varint(h["counts"][k]) for k in S._COUNTS) if counts is None else counts)
    s["HEAD"] = bytes([S.PROFILES.index(h["profile"])]) + struct.pack("<4d", *g) + c + n
    return pack(s)


def with_section(data: bytes, tag: str, payload: bytes) -> bytes:
    s = sections(data)
    s[tag] = payload
    return pack(s)


def attr_payload(raw: bytes, size: int | None = None) -> bytes:
    return S._varint(len(raw) if size is None else size) + zlib.compress(raw, 9)


def with_attr(data: bytes, table) -> bytes:
    raw = table if isinstance(table, bytes) else json.dumps(table).encode()
    return with_section(data, "ATTR", attr_payload(raw))


def n_features(data: bytes) -> int:
    return S.read_header(sections(data)["HEAD"])["counts"]["features"]


def typed_table(data: bytes, kind: str, bad) -> dict:
    """A by-columns table whose column ``c`` of type `kind` holds `bad` in its last row."""
    f = n_features(data)
    good = {"float": 1.5, "date": "2020-01-02", "datetime": "2020-01-02T03:04:05",
            "bytes": "00ff", "int": "9007199254740993"}[kind]
    return {"names": ["c"], "id_column": None, "ids": list(range(f)),
            "columns": {"c": [good] * (f - 1) + [bad]}, "types": {"c": kind}}


def rows(f: int, last: bytes) -> bytes:
    """A by-rows table of `f` features, the last with the properties text `last`."""
    items = [b'{"id": %d, "properties": {}}' % i for i in range(f - 1)]
    return b'{"features": [' + b",".join(items + [b'{"id": -1, "properties": ' + last + b"}"]) \
        + b"]}"


def bomb(size: int) -> bytes:
    """zlib of `size` zero bytes, made in pieces."""
    c = zlib.compressobj(9)
    chunk = bytes(1 << 20)
    out = [c.compress(chunk) for _ in range(size >> 20)]
    out.append(c.compress(bytes(size & ((1 << 20) - 1))))
    return b"".join(out) + c.flush()


def cases() -> dict[str, tuple[bytes, str]]:
    """name -> (stream, the section both decoders must name)."""
    compact, paper = base("compact"), base("paper")
    f = n_features(compact)
    sc, sp = sections(compact), sections(paper)
    n_paper = S.read_header(sp["HEAD"])["counts"]["nodes"]
    out = {
        # Counts no payload of that length can hold.
        "count_nodes_2_27_compact": (with_header(compact, nodes=2**27), "NODE"),
        "count_nodes_2_31_compact": (with_header(compact, nodes=2**31), "NODE"),
        "count_nodes_2_40_minus_1": (with_header(compact, nodes=2**40 - 1), "NODE"),
        "count_nodes_2_40": (with_header(compact, nodes=2**40), "HEAD"),
        "count_nodes_2_27_paper": (with_header(paper, nodes=2**27), "NODE"),
        "count_constraints_2_27": (with_header(compact, constraints=2**27), "HEAD"),
        "count_constraints_beyond_payload": (
            with_header(compact, constraints=int(S.read_header(sc["HEAD"])["counts"]["edges"])),
            "CONS"),
        "count_triangles_beyond_nodes": (with_header(compact, triangles=2**30), "HEAD"),
        "count_regions_beyond_triangles": (with_header(compact, regions=2**30), "HEAD"),
        # Decompressed sizes: declared, capped.
        "zlib_bomb_paper_node": (with_section(paper, "NODE", bomb(8 * n_paper + (8 << 20))),
                                 "NODE"),
        "zlib_bomb_attr_declared": (with_section(compact, "ATTR", S._varint(3 << 30)
                                                 + bomb(8 << 20)), "ATTR"),
        # Beyond the decoders' limit (the tests set it to LIMIT bytes).
        "zlib_bomb_attr_v2_1": (pack(sections(paper) | {"ATTR": bomb(4 * LIMIT)}, (2, 1)),
                                "ATTR"),
        "attr_declared_beyond_limit": (with_section(compact, "ATTR", attr_payload(
            b'{"features": [%s]}' % b",".join([b'{"id": 0}'] * f) + b" " * 2 * LIMIT)), "ATTR"),
        "attr_size_lies": (with_section(compact, "ATTR", attr_payload(b"{}", size=3)), "ATTR"),
        # Varints: bounded length, no over-long encoding.
        "head_varint_10_6_continuation_bytes": (
            raw_header(compact, crs=b"\x80" * 10**6 + b"\x01"), "HEAD"),
        "head_varint_overlong_zero": (raw_header(compact, crs=b"\x80\x00"), "HEAD"),
        "head_varint_overlong_count": (
            raw_header(compact, counts=b"".join(
                S._varint(v) if k else bytes([0x80 | v & 0x7F, v >> 7 | 0x80, 0])
                for k, v in enumerate(S.read_header(sc["HEAD"])["counts"].values()))),
            "HEAD"),
        # Paper faces: seeds are vertex sums of a triangle, at most one per region.
        "paper_face_100000_seeds": (with_section(paper, "FACE", zlib.compress(
            struct.pack("<qqi", 1, 1, 0) * 100_000)), "FACE"),
        "paper_face_seed_not_a_vertex_sum": (with_section(paper, "FACE", zlib.compress(
            struct.pack("<qqi", 1, 1, 0))), "FACE"),
        "paper_cons_unsorted": (with_header(with_section(paper, "CONS", zlib.compress(
            struct.pack("<4I", 2, 3, 0, 1))), constraints=2), "CONS"),
        "paper_cons_from_above_to": (with_header(with_section(paper, "CONS", zlib.compress(
            struct.pack("<2I", 3, 2))), constraints=1), "CONS"),
        # The header's grid and CRS.
        "head_crs_garbage": (raw_header(compact, crs=b"\x06\x00\x01\x02ab"), "HEAD"),
        "head_crs_not_utf8": (raw_header(compact, crs=b"\x03\xff\xfe"), "HEAD"),
        "head_crs_blank": (raw_header(compact, crs=b"\x03 \n"), "HEAD"),
        "head_grid_origin_nan": (raw_header(compact, grid=(float("nan"), 0, 1, 1)), "HEAD"),
        "head_grid_scale_zero": (raw_header(compact, grid=(0, 0, 0, 1)), "HEAD"),
        "head_grid_scale_infinite": (raw_header(compact, grid=(0, 0, 1, float("inf"))), "HEAD"),
        "head_grid_overflows": (raw_header(compact, grid=(0, 0, 1e300, 1)), "HEAD"),
        # ATTR: strict JSON that reads the same in every decoder.
        "attr_nan": (with_attr(compact, rows(f, b'{"v": NaN}')), "ATTR"),
        "attr_infinity_literal": (with_attr(compact, json.dumps(typed_table(
            compact, "float", 1.0)).replace("1.0]", "Infinity]").encode()), "ATTR"),
        "attr_number_beyond_double": (with_attr(compact, json.dumps(
            typed_table(compact, "float", 1.0)).replace("1.0]", "1e400]").encode()), "ATTR"),
        "attr_integer_2_53_plus_1": (with_attr(compact, {
            "features": [{"id": 2**53 + 1 if i == 0 else i, "properties": {}}
                         for i in range(f)]}), "ATTR"),
        "attr_nested_200000_deep": (with_attr(compact, rows(
            f, b'{"v": ' + b"[" * 200_000 + b"]" * 200_000 + b"}")), "ATTR"),
        "attr_nested_65_deep": (with_attr(compact, rows(
            f, b'{"v": ' + b"[" * 61 + b"]" * 61 + b"}")), "ATTR"),
        "attr_float_column_holds_a_list": (with_attr(compact, typed_table(compact, "float",
                                                                          [1, 2])), "ATTR"),
        "attr_date_column_holds_5": (with_attr(compact, typed_table(compact, "date", 5)),
                                     "ATTR"),
        "attr_date_column_holds_february_30": (
            with_attr(compact, typed_table(compact, "date", "2021-02-30")), "ATTR"),
        "attr_datetime_column_holds_hour_24": (
            with_attr(compact, typed_table(compact, "datetime", "2021-02-03T24:00:00")),
            "ATTR"),
        "attr_bytes_column_holds_7": (with_attr(compact, typed_table(compact, "bytes", 7)),
                                      "ATTR"),
        "attr_bytes_column_holds_odd_hex": (with_attr(compact, typed_table(compact, "bytes",
                                                                           "0ff")), "ATTR"),
        "attr_int_column_holds_a_fraction": (
            with_attr(compact, typed_table(compact, "int", 1.5)), "ATTR"),
        "attr_duplicate_names": (with_attr(compact, {
            "names": ["a", "a"], "id_column": None, "ids": list(range(f)),
            "columns": {"a": [0] * f}}), "ATTR"),
        "attr_no_id_column_member": (with_attr(compact, {
            "names": ["a"], "ids": list(range(f)), "columns": {"a": [0] * f}}), "ATTR"),
        "attr_not_utf8": (with_attr(compact, b'{"features": "\xff"}'), "ATTR"),
        # zlib streams fill their payload: nothing after them.
        "trailing_byte_after_attr_zlib": (with_section(compact, "ATTR", sc["ATTR"] + b"\0"),
                                          "ATTR"),
        "trailing_bytes_after_paper_node_zlib": (
            with_section(paper, "NODE", sp["NODE"] + b"\1\2\3\4\5"), "NODE"),
        "trailing_json_after_attr_table": (with_attr(compact, json.dumps(
            typed_table(compact, "float", 1.0)).encode() + b" x"), "ATTR"),
    }
    return out


def accepted() -> dict[str, bytes]:
    """Streams at the edge of the rules, which both decoders must accept (and read alike)."""
    compact, paper = base("compact"), base("paper")  # paper: its NODE reads alike in every 2.x
    f = n_features(compact)
    return {
        "attr_integer_2_53": with_attr(compact, {
            "features": [{"id": 2**53 if i == 0 else -(2**53) if i == 1 else i,
                          "properties": {}} for i in range(f)]}),
        "attr_nested_64_deep": with_attr(compact, rows(
            f, b'{"v": ' + b"[" * 60 + b"]" * 60 + b"}")),
        "attr_typed_values": with_attr(compact, {
            "names": ["f", "d", "t", "b", "i"], "id_column": None, "ids": list(range(f)),
            "columns": {"f": ["Infinity"] + [None] * (f - 1),
                        "d": ["2024-02-29"] * f, "t": ["2024-02-29T23:59:59.123456+05:30"] * f,
                        "b": [""] * f, "i": ["-18446744073709551615"] * f},
            "types": {"f": "float", "d": "date", "t": "datetime", "b": "bytes", "i": "int"}}),
        "version_2_1_without_attr_size": pack(
            sections(paper) | {"ATTR": zlib.compress(json.dumps(
                {"features": [{"id": i, "properties": {}} for i in range(f)]}).encode())},
            (2, 1)),
        "crs_wkt_with_newlines": raw_header(compact, crs=S._varint(14) + b'GEOGCS["x",\n]'),
    }

