"""What `pmcdt.read` of a GDAL file imports: pyogrio without pandas, geopandas, pyproj or
pyarrow (pyogrio's `_compat` probes them), with pyogrio's own flags as a plain import sets
them, and geopandas still usable afterwards in the same process."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

DATA = Path(__file__).parent / "data"
COLUMBUS = DATA / "real" / "columbus" / "columbus.shp"
PROBED = ("pandas", "geopandas", "pyproj", "pyarrow")

FLAGS = ("import json, pyogrio._compat as c\n"
         "print(json.dumps({k: getattr(c, k) for k in dir(c) if k.isupper()}))\n")


def _run(code: str) -> str:
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=False, timeout=120)
    assert out.returncode == 0, out.stderr
    return out.stdout.strip().splitlines()[-1]


def test_read_of_a_gdal_file_imports_none_of_the_probed_libraries():
    code = (f"import sys, pmcdt\nm = pmcdt.read({str(COLUMBUS)!r}, progress=False)\n"
            "assert m.n_features == 49, m.n_features\n"
            f"print(sorted(x for x in {PROBED!r} if x in sys.modules))\n")
    assert _run(code) == "[]"


def test_pyogrio_flags_equal_a_plain_import():
    mine = json.loads(_run("from pmcdt.io.gdal import import_pyogrio\nimport_pyogrio()\n"
                           + FLAGS))
    plain = json.loads(_run("import pyogrio\n" + FLAGS))
    assert mine == plain
    assert mine["HAS_GEOPANDAS"] and mine["HAS_PYARROW"]  # installed here: the stand-ins said so


def test_geopandas_after_the_read_writes_through_pyogrio(tmp_path):
    out = tmp_path / "columbus.gpkg"
    code = (f"import pmcdt\nm = pmcdt.read({str(COLUMBUS)!r}, progress=False)\n"
            "import geopandas, pyogrio\n"
            f"g = geopandas.read_file({str(COLUMBUS)!r}, engine='pyogrio')\n"
            f"g.to_file({str(out)!r}, engine='pyogrio')\n"
            f"print(len(pyogrio.read_dataframe({str(out)!r})))\n")
    assert _run(code) == "49"


def test_with_other_threads_a_plain_import():
    code = ("import sys, threading\nev = threading.Event()\n"
            "t = threading.Thread(target=ev.wait)\nt.start()\n"
            "from pmcdt.io.gdal import import_pyogrio\nimport_pyogrio()\nev.set()\nt.join()\n"
            f"print(sorted(x for x in {PROBED!r} if x in sys.modules))\n")
    assert _run(code) == repr(sorted(PROBED))
