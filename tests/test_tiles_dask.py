"""`pmcdt.tiles` on a real Dask cluster: a 2-worker LocalCluster, as `pmcdt tiles` starts."""

from __future__ import annotations

import glob

import pytest
from test_tiles import assert_same, stitched, whole_features

import pmcdt
from pmcdt.tiles import tiles

distributed = pytest.importorskip("distributed")


def test_tiles_on_a_local_cluster_equal_the_whole_map(tmp_path, data_dir):
    src = data_dir / "synthetic" / "voronoi.geojson"
    res = tiles(src, tmp_path / "v", zoom=2, batch_size=700)  # a LocalCluster, 5 batches
    files = glob.glob(str(tmp_path / "v" / "2" / "*" / "*.pmcdt"))
    assert len(files) == len(res.tiles) == 16
    assert_same(stitched([open(f, "rb").read() for f in files]),
                whole_features(pmcdt.encode(src)))


def test_tiles_on_a_running_cluster_by_client(tmp_path, data_dir):
    """Any running cluster: here a client of an in-process one with two worker threads."""
    with distributed.LocalCluster(n_workers=2, processes=False, dashboard_address=":0") as c, \
            distributed.Client(c) as client:
        src = data_dir / "real" / "states-10m.json"
        tiles(src, tmp_path / "s", tile_size=30000, layer="states", scheduler=client)
        assert client.status == "running"  # the caller's client is left open
    files = glob.glob(str(tmp_path / "s" / "*" / "*" / "*.pmcdt"))
    assert_same(stitched([open(f, "rb").read() for f in files]),
                whole_features(pmcdt.encode(src, layer="states")))
