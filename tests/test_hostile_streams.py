"""Hostile streams (valid checksums, lying sections) in both decoders.

Every case of `hostile.cases()` is a regression test named after it, in the Python decoder
and in the browser decoder (web/pmcdt.js in node): both must reject it naming the same
section, before allocating what the stream cannot justify.  The streams of
`hostile.accepted()` sit at the edge of the rules: both decoders read them, alike.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import hostile
import pytest
from test_browser_decoder import js_decode, web  # noqa: F401 (the fixture)

from pmcdt.codec import StreamError, decode

CASES = hostile.cases()
ACCEPTED = hostile.accepted()


@pytest.mark.parametrize("name", sorted(CASES))
def test_hostile_stream_rejected_by_the_python_decoder(name):
    data, section = CASES[name]
    with pytest.raises(StreamError) as err:
        decode(data, max_inflated=hostile.LIMIT)
    assert err.value.section == section, str(err.value)
    assert str(err.value).startswith(f"pmcdt stream, section {section}: ")


@pytest.fixture(scope="module")
def js_results(web, tmp_path_factory) -> dict[str, dict]:  # noqa: F811 (the fixture)
    out = tmp_path_factory.mktemp("hostile")
    paths = []
    for name, data in [(n, d) for n, (d, _) in CASES.items()] + list(ACCEPTED.items()):
        paths.append(out / f"{name}.pmcdt")
        paths[-1].write_bytes(data)
    cmd = [*map(str, paths), f"--max-inflated={hostile.LIMIT}"]
    return {Path(r["file"]).stem: r for r in js_decode(cmd)}


@pytest.mark.parametrize("name", sorted(CASES))
def test_hostile_stream_rejected_by_the_browser_decoder(js_results, name):
    got, section = js_results[name], CASES[name][1]
    assert not got["ok"], f"{name}: decoded"
    assert got["name"] == "StreamError", got
    assert got["section"] == section, got


@pytest.mark.parametrize("name", sorted(ACCEPTED))
def test_edge_of_the_rules_read_alike_by_both_decoders(js_results, name):
    ref = decode(ACCEPTED[name], _stream_order=True)
    got = js_results[name]
    assert got["ok"], got
    assert got["features"] == ref.features
    assert got["columnTypes"] == ref.column_types


def test_hostile_streams_stay_within_memory():
    """All the cases in one process, at the default limits but the inflation one: the peak
    resident size stays far below what the lying counts ask for (2^27 nodes: gigabytes;
    2^27 nodes alone would need gigabytes)."""
    # The high-water mark is reset first: a child inherits its parent's (pytest's) peak.
    code = (
        "import re, sys; sys.path.insert(0, sys.argv[1]); import hostile\n"
        "from pmcdt.codec import StreamError, decode\n"
        "cases = hostile.cases()\n"
        "open('/proc/self/clear_refs', 'w').write('5')\n"
        "for data, _ in cases.values():\n"
        "    try: decode(data, max_inflated=hostile.LIMIT)\n"
        "    except StreamError: pass\n"
        "print(re.search(r'VmHWM:\\s+(\\d+)', open('/proc/self/status').read()).group(1))\n")
    r = subprocess.run([sys.executable, "-c", code, str(Path(__file__).parent)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    assert int(r.stdout.split()[-1]) < 600 << 10, f"peak RSS {r.stdout.split()[-1]} KiB"
