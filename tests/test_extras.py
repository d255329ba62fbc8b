"""The optional parts are extras: with their libraries missing, reading, encoding and decoding
still work, and each optional part names the extra that installs it in one line."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

DATA = Path(__file__).resolve().parent / "data"

#: The libraries of the extras server, client, render, geo and dask (pandas comes with geo).
OPTIONAL = ["starlette", "uvicorn", "httpx", "matplotlib", "geopandas", "pandas", "dask",
            "distributed"]

BLOCK = f"""
import importlib.abc, sys
class Refuse(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in {OPTIONAL!r}:
            raise ModuleNotFoundError(f"No module named {{name!r}}", name=name)
sys.meta_path.insert(0, Refuse())
"""


def run_without_extras(code: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", BLOCK + textwrap.dedent(code)],
                          capture_output=True, text=True, timeout=300)


def test_encode_and_decode_need_no_extra():
    r = run_without_extras(f"""
        import sys
        import pmcdt
        data = pmcdt.encode({str(DATA / "synthetic" / "nested.geojson")!r})
        dm = pmcdt.decode(data)
        assert len(dm.features) > 0 and len(dm.triangles) > 0
        paper = pmcdt.decode(pmcdt.encode({str(DATA / "synthetic" / "nested.geojson")!r},
                                          profile="paper", budget=None))
        assert len(paper.features) == len(dm.features)
        loaded = sorted(m for m in sys.modules if m.split(".")[0] in {OPTIONAL!r})
        assert not loaded, loaded
        print("ok", len(dm.features))
    """)
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("ok ")


def test_each_optional_part_names_its_extra():
    src = str(DATA / "synthetic" / "nested.geojson")
    r = run_without_extras(f"""
        import pmcdt
        from pmcdt.extras import MissingExtra
        dm = pmcdt.decode(pmcdt.encode({src!r}))
        def extra_of(f):
            try:
                f()
            except MissingExtra as e:
                assert "pip install 'pmcdt[" + e.extra + "]'" in str(e), str(e)
                return e.extra
            raise AssertionError("no MissingExtra")
        def server():
            import pmcdt.server
        def render():
            from pmcdt.render import render
            render(dm, "never-written.png")
        got = [extra_of(server), extra_of(render), extra_of(dm.to_geodataframe),
               extra_of(lambda: pmcdt.Client("http://127.0.0.1:1"))]
        print(" ".join(got))
    """)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["server", "render", "geo", "client"]


def test_cli_names_the_extra_in_one_line(tmp_path):
    stream = tmp_path / "m.pmcdt"
    r = run_without_extras(f"""
        import sys
        from pmcdt.cli import main
        src = {str(DATA / "synthetic" / "nested.geojson")!r}
        assert main(["encode", src, "-o", {str(stream)!r}]) == 0
        codes = [main(["serve", src]), main(["render", {str(stream)!r}, "-o", "x.png"])]
        print(codes, file=sys.stdout)
    """)
    assert r.returncode == 0, r.stderr
    lines = r.stderr.strip().splitlines()
    assert lines == ["pmcdt serve needs the server extra: pip install 'pmcdt[server]'",
                     "pmcdt render needs the render extra: pip install 'pmcdt[render]'"], lines
    assert r.stdout.strip().splitlines()[-1] == "[2, 2]"


def test_decode_to_a_file_needs_no_extra(tmp_path):
    """``pmcdt decode -o`` writes GIS files through GDAL alone: no geopandas, no pandas."""
    stream = tmp_path / "m.pmcdt"
    out, tin = tmp_path / "m.gpkg", tmp_path / "t.fgb"
    r = run_without_extras(f"""
        import sys
        from pmcdt.cli import main
        src = {str(DATA / "real" / "columbus" / "columbus.shp")!r}
        assert main(["encode", src, "-o", {str(stream)!r}]) == 0
        assert main(["decode", {str(stream)!r}, "-o", {str(out)!r}, "--tin", {str(tin)!r}]) == 0
        loaded = sorted(m for m in sys.modules if m.split(".")[0] in {OPTIONAL!r})
        assert not loaded, loaded
    """)
    assert r.returncode == 0, r.stderr
    assert "wrote " + str(out) + ": 49 features" in r.stdout
    import pyogrio

    import pmcdt

    dm = pmcdt.decode(stream.read_bytes())
    info, tris = pyogrio.read_info(out), pyogrio.read_info(tin)
    assert info["features"] == len(dm.features) and "POLYID" in info["fields"].tolist()
    assert tris["features"] == len(dm.triangles) and tris["fields"].tolist() == ["face"]
