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


SIDS = DATA / "real" / "sids2" / "sids2.shp"  # no .prj: a source without a CRS


@pytest.fixture(scope="module")
def crsless_stream(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("cli") / "sids2.pmcdt"
    r = pmcdt("encode", SIDS, "-o", out)
    assert r.returncode == 0, r.stderr
    return out


def test_render_takes_a_bbox_with_negative_coordinates_as_its_own_argument(
        crsless_stream, tmp_path):
    # Found using it: argparse took "-80,35,..." (western longitudes) for an option.
    r = pmcdt("render", crsless_stream, "-o", tmp_path / "w.png", "--bbox", "-80,35,-78,36.5")
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "w.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    r = pmcdt("render", crsless_stream, "-o", tmp_path / "w.png", "--bbox", "-80,35,-78")
    assert r.returncode == 2 and "xmin,ymin,xmax,ymax" in r.stderr


def test_decode_without_a_crs_says_so_once_in_its_own_words(crsless_stream, tmp_path):
    r = pmcdt("decode", crsless_stream, "-o", tmp_path / "s.gpkg", "--tin", tmp_path / "t.gpkg")
    assert r.returncode == 0, r.stderr
    assert "names no CRS" in r.stdout
    assert "Warning" not in r.stderr, r.stderr
