"""The command line, run as a user would: files in, files out, exit codes, no tracebacks."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

DATA = Path(__file__).resolve().parent / "data"
NL = DATA / "real" / "nl-gemeenten.topo.json"



def pmcdt(*args, cwd=None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "pmcdt", *map(str, args)], capture_output=True,
                          text=True, cwd=cwd, timeout=300)


@pytest.fixture(scope="module")
def stream(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("cli") / "nl.pmcdt"
    r = pmcdt("encode", NL, "--object", "gm_features", "-o", out)
    assert r.returncode == 0, r.stderr
    assert "Steiner points" in r.stdout and out.stat().st_size > 0
    return out


def test_info_json_has_grid_sections_and_counts(stream):
    r = pmcdt("info", stream, "--json")
    assert r.returncode == 0, r.stderr
    info = json.loads(r.stdout)
    assert set(info["grid"]) >= {"origin", "scale", "crs"}
    assert sum(info["sections"].values()) == stream.stat().st_size
    assert info["counts"]["features"] == 352
    assert info["counts"]["nodes"] == info["counts"]["original"] + info["counts"]["steiner"]


def test_verify_accepts_its_own_stream_and_rejects_another_map(stream, tmp_path):
    r = pmcdt("verify", NL, stream, "--object", "gm_features", "--json")
    assert r.returncode == 0, r.stdout + r.stderr
    assert json.loads(r.stdout)["ok"] is True
    other = tmp_path / "nation.pmcdt"
    assert pmcdt("encode", NL, "--object", "nl_features", "-o", other).returncode == 0
    r = pmcdt("verify", NL, other, "--object", "gm_features", "--json")
    assert r.returncode == 1
    assert json.loads(r.stdout)["problems"]


@pytest.mark.parametrize("suffix", [".geojson", ".gpkg"])
def test_decode_writes_a_gis_file_with_every_feature(stream, tmp_path, suffix):
    pyogrio = pytest.importorskip("pyogrio")
    out = tmp_path / f"nl{suffix}"
    tin = tmp_path / "tin.gpkg"
    r = pmcdt("decode", stream, "-o", out, "--tin", tin)
    assert r.returncode == 0, r.stderr
    df = pyogrio.read_dataframe(out)
    assert len(df) == 352 and df.geometry.is_valid.all()
    assert len(pyogrio.read_dataframe(tin)) > 352


def test_render_draws_png_and_svg(stream, tmp_path):
    for name in ("map.png", "map.svg"):
        r = pmcdt("render", stream, "-o", tmp_path / name, "--bbox", "5.6,53.3,6.0,53.5")
        assert r.returncode == 0, r.stderr
        assert (tmp_path / name).stat().st_size > 1000
    assert (tmp_path / "map.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("args, message", [
    (["encode", "missing.json", "-o", "x.pmcdt"], "missing.json"),
    (["encode", str(NL), "--object", "nope", "-o", "x.pmcdt"], "nope"),
    (["info", str(NL)], "not a pmcdt stream"),
    (["render", str(NL), "-o", "x.png"], "not a pmcdt stream"),
])
def test_user_errors_exit_2_with_a_message_and_no_traceback(tmp_path, args, message):
    r = pmcdt(*args, cwd=tmp_path)
    assert r.returncode == 2
    assert message in r.stderr
    assert "Traceback" not in r.stderr


def test_a_collapsing_feature_is_kept_empty_unless_drops_are_allowed(tmp_path):
    counties = DATA / "real" / "counties-10m.json"
    r = pmcdt("encode", counties, "--object", "counties", "-o", tmp_path / "c.pmcdt")
    assert r.returncode == 0 and "51610" in r.stderr and "collapses" in r.stderr
    assert "kept with an empty geometry '51610'" in r.stdout
    r = pmcdt("encode", counties, "--object", "counties", "-o", tmp_path / "c.pmcdt",
              "--allow-drops")
    assert r.returncode == 0, r.stderr
    assert "dropped '51610'" in r.stdout


def test_corrupt_stream_names_the_section(stream, tmp_path):
    data = bytearray(stream.read_bytes())
    data[len(data) // 2] ^= 0x55
    bad = tmp_path / "bad.pmcdt"
    bad.write_bytes(bytes(data))
    r = pmcdt("info", bad)
    assert r.returncode == 2 and "section" in r.stderr and "Traceback" not in r.stderr


def test_demo_encodes_decodes_and_draws(tmp_path):
    r = pmcdt("demo", "--out", tmp_path / "demo", "--no-serve")
    assert r.returncode == 0, r.stderr
    assert "compact stream" in r.stdout
    assert (tmp_path / "demo" / "nl.png").stat().st_size > 1000
    # The default stream (constraints, no Steiner point) is the smaller one, and decodes.
    default, conformed = (tmp_path / "demo" / "nl.pmcdt"), (tmp_path / "demo" / "nl-compact.pmcdt")
    assert 0 < default.stat().st_size < conformed.stat().st_size
    assert pmcdt("info", default).returncode == 0


SIDS = DATA / "real" / "sids2" / "sids2.shp"  # no .prj, lon/lat coordinates
CADASTRE = DATA / "synthetic" / "cadastre.geojson"  # an integer plane: no CRS at all


@pytest.fixture(scope="module")
def sids_stream(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("cli") / "sids2.pmcdt"
    r = pmcdt("encode", SIDS, "-o", out)
    assert r.returncode == 0, r.stderr
    return out


@pytest.fixture(scope="module")
def crsless_stream(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("cli") / "cadastre.pmcdt"
    r = pmcdt("encode", CADASTRE, "-o", out)
    assert r.returncode == 0, r.stderr
    assert "crs unknown" in r.stdout
    return out


def test_render_takes_a_bbox_with_negative_coordinates_as_its_own_argument(
        sids_stream, tmp_path):
    # Found using it: argparse took "-80,35,..." (western longitudes) for an option.
    r = pmcdt("render", sids_stream, "-o", tmp_path / "w.png", "--bbox", "-80,35,-78,36.5")
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "w.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    r = pmcdt("render", sids_stream, "-o", tmp_path / "w.png", "--bbox", "-80,35,-78")
    assert r.returncode == 2 and "xmin,ymin,xmax,ymax" in r.stderr


def test_decode_without_a_crs_says_so_once_in_its_own_words(crsless_stream, tmp_path):
    r = pmcdt("decode", crsless_stream, "-o", tmp_path / "s.gpkg", "--tin", tmp_path / "t.gpkg")
    assert r.returncode == 0, r.stderr
    assert "names no CRS" in r.stdout
    assert "Warning" not in r.stderr, r.stderr


def test_a_file_without_crs_in_lonlat_range_is_crs84_in_encode_and_decode(sids_stream,
                                                                           tmp_path):
    """One CRS rule (pmcdt.io.assume_lonlat), the server's too: the stream names CRS84 and
    the decoded file has it."""
    import pyogrio

    r = pmcdt("info", sids_stream, "--json")
    assert json.loads(r.stdout)["grid"]["crs"] == "OGC:CRS84"
    r = pmcdt("decode", sids_stream, "-o", tmp_path / "s.gpkg")
    assert r.returncode == 0 and "names no CRS" not in r.stdout, r.stdout
    crs = pyogrio.read_info(tmp_path / "s.gpkg")["crs"]
    assert crs is not None and "4326" in crs or "CRS84" in crs


def _crafted(stream: Path, tmp_path: Path, crs: str) -> Path:
    """The stream with another CRS in its header (checksums recomputed)."""
    from pmcdt.codec import stream as S
    from pmcdt.codec.container import pack, unpack

    s = unpack(stream.read_bytes())
    del s["END "]
    h = S.read_header(s["HEAD"])
    h["grid"]["crs"] = crs
    s["HEAD"] = S._write_header(h)
    out = tmp_path / "crafted.pmcdt"
    out.write_bytes(pack(s))
    return out


def test_decode_of_an_unknown_crs_is_one_line_naming_the_option(crsless_stream, tmp_path):
    bad = _crafted(crsless_stream, tmp_path, "EPSG:999999")
    r = pmcdt("decode", bad, "-o", tmp_path / "x.gpkg")
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "--crs" in r.stderr, r.stderr
    r = pmcdt("decode", bad, "-o", tmp_path / "x.gpkg", "--crs", "EPSG:28992")
    assert r.returncode == 0, r.stderr


def test_warnings_are_one_plain_line_each_and_quiet_silences_them(tmp_path):
    """A GeoJSON ring of two points: GDAL warns, GEOS cannot read it; both as one line."""
    src = tmp_path / "ring2.geojson"
    src.write_text(json.dumps({"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {}, "geometry": {
            "type": "Polygon", "coordinates": [[[0, 0], [1, 1]]]}}]}))
    r = pmcdt("encode", src, "-o", tmp_path / "x.pmcdt")
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    lines = r.stderr.strip().splitlines()
    assert lines[-1].startswith("pmcdt encode: error: ") and "feature 0" in lines[-1]
    assert all(x.startswith("pmcdt encode: ") for x in lines), lines
    assert any("warning: " in x for x in lines) and "UserWarning" not in r.stderr
    assert ".py:" not in r.stderr  # no source file and line number
    r = pmcdt("encode", src, "-o", tmp_path / "x.pmcdt", "--quiet")
    assert r.returncode == 2 and "warning: " not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def test_overlap_rule_is_passed_to_read(tmp_path):
    src = tmp_path / "overlap.geojson"
    src.write_text(json.dumps({"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {"n": k}, "geometry": {
            "type": "Polygon", "coordinates": [[[k, 0], [k + 2, 0], [k + 2, 2], [k, 2], [k, 0]]]}}
        for k in (0, 1)]}))
    r = pmcdt("encode", src, "-o", tmp_path / "x.pmcdt", "--precision", "0.5",
              "--overlap-rule", "error")
    assert r.returncode == 2 and "overlap" in r.stderr, r.stderr
    r = pmcdt("encode", src, "-o", tmp_path / "x.pmcdt", "--precision", "0.5",
              "--overlap-rule", "last")
    assert r.returncode == 0, r.stderr
    r = pmcdt("encode", src, "-o", tmp_path / "x.pmcdt", "--overlap-rule", "nonsense")
    assert r.returncode == 2 and "invalid choice" in r.stderr


def test_levels_encode_info_decode_and_render(tmp_path):
    """encode --levels, info --json levels (coarsest first), decode / render --level K."""
    import geopandas as gpd

    out = tmp_path / "nl-levels.pmcdt"
    r = pmcdt("encode", NL, "--object", "gm_features", "--levels", "3", "-o", out)
    assert r.returncode == 0, r.stderr
    info = json.loads(pmcdt("info", out, "--json").stdout)
    levels = info["levels"]
    assert len(levels) == 3 and levels[-1]["tolerance"] == 0
    assert [x["tolerance"] for x in levels] == sorted((x["tolerance"] for x in levels),
                                                       reverse=True)
    assert levels[0]["bytes"] < levels[1]["bytes"] < levels[2]["bytes"] < out.stat().st_size
    assert sum(info["sections"].values()) == out.stat().st_size
    coarse, exact = tmp_path / "l0.gpkg", tmp_path / "last.gpkg"
    assert pmcdt("decode", out, "--level", "0", "-o", coarse).returncode == 0
    assert pmcdt("decode", out, "-o", exact).returncode == 0
    a, b = gpd.read_file(coarse), gpd.read_file(exact)
    assert len(a) == len(b) == 352
    n_vertices = [int(g.count_coordinates().sum()) for g in (a.geometry, b.geometry)]
    assert n_vertices[0] < n_vertices[1]
    assert pmcdt("render", out, "--level", "0", "-o", tmp_path / "l0.png").returncode == 0
    r = pmcdt("decode", out, "--level", "5", "-o", tmp_path / "x.gpkg")
    assert r.returncode == 2 and "levels 0 to 2" in r.stderr and "Traceback" not in r.stderr
    r = pmcdt("encode", NL, "--object", "gm_features", "--levels", "0", "-o", out)
    assert r.returncode == 2 and "levels >= 1" in r.stderr
