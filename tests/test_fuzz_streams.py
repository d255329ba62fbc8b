"""The stream fuzz target (fuzz_streams.py) run briefly: hypothesis drives the mutations of
two small streams (every checksum recomputed), and a seeded corpus of mutants is decoded by
both decoders, which must agree on each (decoded, or rejected naming the same section).

Longer on demand: ``PMCDT_FUZZ_EXAMPLES=5000 PMCDT_FUZZ_CORPUS=3000 make test`` or ``make
fuzz`` (atheris, coverage-guided).
"""

from __future__ import annotations

import os
import signal
from contextlib import contextmanager

import fuzz_streams as F
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_browser_decoder import js_decode, web  # noqa: F401 (the fixture)

BASES = F.bases()
EXAMPLES = int(os.environ.get("PMCDT_FUZZ_EXAMPLES", "150"))
CORPUS = int(os.environ.get("PMCDT_FUZZ_CORPUS", "300"))


@contextmanager
def within(seconds: int):
    """Fail (instead of hanging) when the body takes longer: work must be linear in the
    stream, and these streams are a few KB."""
    def late(*_):
        raise AssertionError(f"decoding took more than {seconds} s")

    old = signal.signal(signal.SIGALRM, late)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


@settings(max_examples=EXAMPLES, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(st.integers(0, len(BASES) - 1), st.binary(min_size=4, max_size=80))
def test_fuzzed_streams_decode_or_raise_stream_error(k, data):
    stream = F.mutant(BASES[k], data)
    with within(60):
        F.outcome(stream)  # any exception but StreamError fails the test


def test_both_decoders_agree_on_fuzzed_streams(web, tmp_path):  # noqa: F811 (the fixture)
    streams = F.corpus(CORPUS)
    paths = []
    for k, data in enumerate(streams):
        paths.append(tmp_path / f"m{k}.pmcdt")
        paths[-1].write_bytes(data)
    results = js_decode([*paths, f"--max-inflated={F.LIMIT}"], errors_only=True)
    assert len(results) == len(streams)
    rejected = 0
    for k, (data, got) in enumerate(zip(streams, results)):
        want = F.outcome(data)
        have = "ok" if got["ok"] else f"{got['name']} {got['section']}"
        assert have == want, f"mutant {k}: Python {want}, browser {have}: {got}"
        rejected += want != "ok"
    assert rejected > len(streams) // 2  # the mutants do attack
