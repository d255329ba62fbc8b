"""Fingerprints of every stream the test maps give: a refactor of the core must leave them equal.

Encodes every map of tests/data that tests/test_pipeline.py encodes, in both profiles, unbudgeted
(or with the test's budget for the thin-corridor maps) and with the default budget ("auto"), and
prints one sha256 per stream.  ``--write FILE`` stores them, ``--check FILE`` compares against a
stored set and exits 1 naming every stream that changed.

    python bench/stream_hashes.py --write /tmp/before.json   # before a change
    python bench/stream_hashes.py --check /tmp/before.json   # after it
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import warnings
from pathlib import Path

from pmcdt.codec import encode
from pmcdt.embed import embed
from pmcdt.pipeline import planar_map_of, resolve_budget, triangulate

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))
from test_pipeline import BUDGET, BUDGET_MAPS, DATA, MAPS  # noqa: E402


def fingerprints() -> dict[str, str]:
    """sha256 of every stream, keyed by map, profile and budget."""
    out = {}
    for path, opts in MAPS + BUDGET_MAPS:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            pm = planar_map_of(DATA / path, on_error="warn", **opts)
        fixed = BUDGET if (path, opts) in BUDGET_MAPS else None
        for profile in ("compact", "paper"):
            for name, budget in (("fixed", fixed), ("auto", resolve_budget("auto", profile))):
                data = encode(embed(pm, triangulate(pm, budget=budget)), profile=profile)
                key = f"{path}:{profile}:{name}"
                out[key] = hashlib.sha256(data).hexdigest()
                print(f"{out[key][:16]}  {len(data):>9,}  {key}", flush=True)
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    group = ap.add_mutually_exclusive_group()
    group.add_argument("--write", type=Path, help="store the fingerprints in this JSON file")
    group.add_argument("--check", type=Path, help="compare with fingerprints stored by --write")
    args = ap.parse_args()
    now = fingerprints()
    if args.write:
        args.write.write_text(json.dumps(now, indent=1, sort_keys=True) + "\n")
    if args.check:
        before = json.loads(args.check.read_text())
        changed = sorted(k for k in before.keys() | now.keys() if before.get(k) != now.get(k))
        for k in changed:
            print(f"CHANGED {k}", file=sys.stderr)
        print(f"{len(now) - len(changed)} of {len(now)} streams unchanged")
        return 1 if changed else 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
