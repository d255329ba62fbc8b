"""Command line: ``pmcdt encode | decode | info | verify | render | demo | serve | tiles``.

User errors (a missing file, a bad option, a corrupt stream, an invalid map)
print one line on stderr and exit with status 2; nothing else prints a traceback.
Warnings print as one plain line each on stderr (``--quiet``: none).
"""

from __future__ import annotations

import argparse
import json
import re
import sys
import time
import warnings
from importlib import resources
from pathlib import Path

from .codec import StreamError, decode, section_sizes
from .extras import MissingExtra

EXIT_USER_ERROR = 2


def _read_options(args: argparse.Namespace) -> dict:
    opts = {"layer": args.layer or args.object, "id_field": args.id_field,
            "precision": args.precision, "bits": args.bits, "snap": args.snap,
            "overlap_rule": args.overlap_rule,
            "on_error": "warn" if args.allow_drops else None}
    return {k: v for k, v in opts.items() if v is not None}


def _add_read_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--layer", help="layer of a multi-layer file")
    p.add_argument("--object", help="object of a TopoJSON file")
    p.add_argument("--id-field", help="attribute that identifies features")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--precision", type=float, help="grid cell size in CRS units")
    g.add_argument("--bits", type=int, help="grid bits per axis (at most 30)")
    p.add_argument("--snap", type=float, help="snapping tolerance in grid cells")
    p.add_argument("--allow-drops", action="store_true",
                   help="drop features that cannot be kept (collapsed on the grid, not polygons) "
                        "with a warning naming each, instead of stopping with an error")
    from .planarmap import RULES

    p.add_argument("--overlap-rule", choices=sorted(RULES),
                   help="which feature gets an area that several cover: "
                        + "; ".join(f"{k}: {v}" for k, v in RULES.items())
                        + " (default: first)")


def cmd_encode(args: argparse.Namespace) -> int:
    from .pipeline import Pipeline

    job = Pipeline(profile=args.profile, budget=args.budget, read_options=_read_options(args))
    if args.levels is not None:
        return _encode_levels(args, job)
    res = job.encode(args.input)
    Path(args.output).write_bytes(res.data)
    _print_encoded(str(args.input), res)
    print(f"wrote {args.output}: {len(res.data):,} bytes ({args.profile} profile)")
    return 0


def _print_encoded(name: str, res) -> None:
    """What an encoding read, added and took (`pipeline.Encoded`)."""
    pm = res.planar_map
    print(f"{name}: {len(pm.features.ids)} features, {len(pm.points):,} vertices, "
          f"{len(pm.segments):,} segments")
    print(f"  {pm.grid}")
    report = str(getattr(pm, "report", "") or "").strip()
    if report:
        print("  " + report.replace("\n", "\n  "))
    print(f"  {res.steiner:,} Steiner points, {res.constraints:,} explicit constraints")
    print("  " + _timings(res))


def _timings(res) -> str:
    return ", ".join(f"{k} {v:.2f} s" for k, v in res.seconds.items())


def _encode_levels(args: argparse.Namespace, job) -> int:
    """``encode --levels``: a progressive stream of the map's levels (docs/levels.md)."""
    from .codec.progressive import level_info
    from .levels.stream import encode_progressive

    if args.profile != "compact":
        raise ValueError("--levels writes the compact profile only; drop --profile paper")
    t = time.perf_counter()
    pm = job.read(args.input)
    read_seconds = time.perf_counter() - t
    t = time.perf_counter()
    data = encode_progressive(pm, levels=None if args.levels == 0 else args.levels)
    seconds = time.perf_counter() - t
    Path(args.output).write_bytes(data)
    print(f"{args.input}: {len(pm.features.ids)} features, {len(pm.points):,} vertices")
    for r in level_info(data):
        print(f"  level {r['level']}: tolerance {r['tolerance']:.4g} cells, {r['nodes']:,} "
              f"nodes, {r['features']:,} features, prefix {r['bytes']:,} bytes")
    print(f"  read {read_seconds:.2f} s, levels and encode {seconds:.2f} s")
    print(f"wrote {args.output}: {len(data):,} bytes (progressive, compact profile)")
    return 0


def cmd_decode(args: argparse.Namespace) -> int:
    dm = decode(Path(args.input).read_bytes(), level=args.level)
    out = Path(args.output)
    if args.crs is not None:
        from dataclasses import replace

        dm.grid = replace(dm.grid, crs=args.crs)
    _check_crs(dm.grid.crs)
    from .io.write import driver_for, write_map, write_triangles

    driver_for(out)  # an unknown format is said before any work
    if args.tin:
        driver_for(args.tin)
    rows = write_map(dm, out)
    if args.tin:
        write_triangles(dm, args.tin)
    print(f"wrote {out}: {rows} features")
    if dm.grid.crs is None:
        print("  the stream names no CRS (its source did not): the output has none either")
    return 0


def _check_crs(crs: str | None) -> None:
    """A CRS the output file can name, else ValueError naming it and the option that helps."""
    if crs is None:
        return
    import pyproj

    try:
        pyproj.CRS.from_user_input(crs)
    except pyproj.exceptions.CRSError:
        raise ValueError(f"the stream's CRS {crs[:60]!r} is not one pyproj knows; name the "
                         "right one with --crs (EPSG:xxxx or WKT)") from None


def stream_info(data: bytes) -> dict:
    """Counts, grid and bytes per section of a stream (decoding it fully to check it)."""
    from .codec.container import is_progressive

    if is_progressive(data):
        from .codec.progressive import progressive_info

        return progressive_info(data)
    sizes = section_sizes(data)
    dm = decode(data)
    from .codec import read_header
    from .codec.container import unpack

    header = read_header(unpack(data)["HEAD"])
    bbox = (dm.points.min(axis=0).tolist() + dm.points.max(axis=0).tolist()
            if len(dm.points) else None)
    return {"bytes": len(data), "profile": header["profile"], "grid": header["grid"],
            "bbox": bbox, "counts": header["counts"] | {
                "steiner": int(dm.is_steiner.sum())}, "sections": sizes}


def cmd_info(args: argparse.Namespace) -> int:
    info = stream_info(Path(args.input).read_bytes())
    if args.json:
        print(json.dumps(info, indent=2))
        return 0
    g, c = info["grid"], info["counts"]
    print(f"{args.input}: {info['bytes']:,} bytes, {info['profile']} profile")
    print(f"  grid: origin {g['origin']}, scale {g['scale']}, crs {g['crs']}")
    print(f"  nodes {c['nodes']:,} ({c['original']:,} original, {c['steiner']:,} Steiner), "
          f"triangles {c['triangles']:,}, edges {c['edges']:,} ({c['map_edges']:,} map), "
          f"constraints {c['constraints']:,}, faces {c['regions']:,}, features {c['features']:,}")
    for name, size in info["sections"].items():
        print(f"  {name:10s} {size:>10,} bytes")
    for r in info.get("levels", []):
        print(f"  level {r['level']}: tolerance {r['tolerance']:.4g} cells, {r['nodes']:,} nodes,"
              f" {r['features']:,} features, prefix {r['bytes']:,} bytes")
    return 0


def cmd_verify(args: argparse.Namespace) -> int:
    from .verify import verify

    result = verify(args.input, Path(args.stream).read_bytes(), **_read_options(args))
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        state = "OK" if result["ok"] else "MISMATCH"
        print(f"{state}: {result['features_equal']}/{result['features']} features equal")
        for line in result["problems"][:20]:
            print(f"  {line}")
    return 0 if result["ok"] else 1


def cmd_render(args: argparse.Namespace) -> int:
    from .render import render

    dm = decode(Path(args.input).read_bytes(), level=args.level)
    bbox = tuple(float(v) for v in args.bbox.split(",")) if args.bbox else None
    if bbox is not None and len(bbox) != 4:
        raise ValueError("--bbox takes xmin,ymin,xmax,ymax")
    render(dm, args.output, bbox=bbox)
    print(f"wrote {args.output}")
    return 0


def demo_map_path() -> Path:
    return Path(str(resources.files("pmcdt") / "data" / "nl-gemeenten.topo.json"))


def cmd_demo(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from .embed import embed
    from .pipeline import Pipeline
    from .render import render

    if not args.no_serve:
        _check_port(args.host, args.port)  # before the work, not after it
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    src = demo_map_path()
    print(f"pmcdt demo: the Dutch municipalities ({src.name}), the paper's test country")
    # Every segment conformed (no budget): the paper's method, in both profiles.
    conformed = Pipeline(budget=None, read_options={"layer": "gm_features"})
    res = conformed.encode(src)
    pm, cf = res.planar_map, res.triangulation
    sizes = {"compact": len(res.data)}
    (out / "nl-compact.pmcdt").write_bytes(res.data)
    paper = replace(conformed, profile="paper").stream(embed(pm, cf))
    (out / "nl-paper.pmcdt").write_bytes(paper)
    sizes["paper"] = len(paper)
    t0 = time.perf_counter()
    dm = decode(res.data)
    t1 = time.perf_counter()
    # What `pmcdt encode` makes by default: explicit constraints instead of Steiner points.
    default = Pipeline().encode(pm).data
    (out / "nl.pmcdt").write_bytes(default)
    render(dm, out / "nl.png")
    print(f"  {len(pm.features.ids)} municipalities, {len(pm.points):,} vertices, "
          f"{len(pm.segments):,} segments")
    print(f"  conforming Delaunay: {res.steiner:,} Steiner points, "
          f"{len(dm.triangles):,} triangles")
    print(f"  TopoJSON input: {src.stat().st_size:,} bytes")
    print(f"  on that triangulation: compact stream {sizes['compact']:,} bytes, paper profile "
          f"{sizes['paper']:,} bytes")
    print(f"  compact stream as `pmcdt encode` makes it (the segments that are not Delaunay "
          f"edges sent as constraints, no Steiner point): {len(default):,} bytes")
    print(f"  {_timings(res)}, decode {t1 - t0:.2f} s")
    print(f"  wrote {out / 'nl.pmcdt'}, {out / 'nl-compact.pmcdt'}, {out / 'nl-paper.pmcdt'} "
          f"and {out / 'nl.png'}")
    if not args.no_serve:
        _serve_demo(src, args.host, args.port)
    return 0


def cmd_serve(args: argparse.Namespace) -> int:
    from .server import serve

    serve(args.paths, host=args.host, port=args.port, workers=args.workers)
    return 0


def _check_port(host: str, port: int) -> None:
    """Raise OSError (reported by main()) when the demo server could not listen there."""
    import socket

    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    with socket.socket(family) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind((host, port))
        except OSError as e:
            raise OSError(f"cannot serve on {host}:{port} ({e.strerror}); "
                          "pick another --port, or --no-serve") from None


def _serve_demo(src: Path, host: str, port: int) -> None:
    """Serve the demo map with the viewer until interrupted, after printing its URL."""
    from .server import serve

    shown = {"0.0.0.0": "127.0.0.1", "::": "[::1]"}.get(host, f"[{host}]" if ":" in host else host)
    print(f"  map server: the viewer is at http://{shown}:{port}/#gm_features "
          f"(OGC API at http://{shown}:{port}/collections); Ctrl-C stops it", flush=True)
    try:
        serve([src], host=host, port=port)
    except KeyboardInterrupt:
        pass


def _budget(text: str):
    if text in ("auto", "none"):
        return None if text == "none" else "auto"
    try:
        v = int(text)
    except ValueError:
        v = -1
    if v < 0:
        raise argparse.ArgumentTypeError(f"expected 'auto', 'none' or a count >= 0, got {text!r}")
    return v


def _levels(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        v = 0
    if v < 1:
        raise argparse.ArgumentTypeError(f"expected a number of levels >= 1, got {text!r}")
    return v


def _common() -> argparse.ArgumentParser:
    """The options of every command (before or after its name)."""
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("-q", "--quiet", action="store_true", default=argparse.SUPPRESS,
                        help="print no warnings (errors still print)")
    return common


def build_parser() -> argparse.ArgumentParser:
    """The parser: one subparser per command, each made by ``command(name, help=...)``."""
    parser = argparse.ArgumentParser(prog="pmcdt", description=__doc__.splitlines()[0],
                                     parents=[_common()])
    sub = parser.add_subparsers(dest="command", required=True)

    def command(name: str, **kw) -> argparse.ArgumentParser:
        return sub.add_parser(name, parents=[_common()], **kw)

    p = command("encode", help="GIS file -> .pmcdt stream")
    p.add_argument("input")
    p.add_argument("-o", "--output", required=True)
    _add_read_options(p)
    p.add_argument("--profile", choices=["compact", "paper"], default="compact")
    p.add_argument("--budget", type=_budget, default="auto",
                   help="Steiner points allowed per segment; a segment that needs more is sent "
                        "as an explicit constraint; 'none' conforms every segment (or fails); "
                        "default 'auto': 0 in the compact profile (a constraint costs less than "
                        "a Steiner point there), 64 in the paper profile")
    p.add_argument("--levels", type=_levels, nargs="?", const=0, metavar="N",
                   help="write a progressive stream of N levels, coarsest first, the last "
                        "exact (docs/levels.md; default N: by the map's extent and detail)")
    p.set_defaults(func=cmd_encode)

    p = command("decode", help=".pmcdt stream -> GIS file")
    p.add_argument("input")
    p.add_argument("-o", "--output", required=True, help=".gpkg, .geojson, .shp or .fgb")
    p.add_argument("--tin", help="also write the triangles (with their face) to this file")
    p.add_argument("--crs", help="write this CRS instead of the stream's (EPSG:xxxx or WKT)")
    p.add_argument("--level", type=int, help="of a progressive stream: 0 the coarsest level "
                                             "(default: the last, exact one)")
    p.set_defaults(func=cmd_decode)

    p = command("info", help="counts, grid and bytes per section of a stream")
    p.add_argument("input")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_info)

    p = command("verify", help="check that a stream decodes to the map of a GIS file")
    p.add_argument("input")
    p.add_argument("stream")
    _add_read_options(p)
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_verify)

    p = command("render", help="draw a stream: faces, map edges, Steiner points")
    p.add_argument("input")
    p.add_argument("-o", "--output", required=True, help=".png or .svg")
    p.add_argument("--bbox", help="xmin,ymin,xmax,ymax in CRS units")
    p.add_argument("--level", type=int, help="of a progressive stream: 0 the coarsest level "
                                             "(default: the last, exact one)")
    p.set_defaults(func=cmd_render)

    p = command("demo", help="encode, decode and draw the bundled Dutch map")
    p.add_argument("--out", default="pmcdt-demo", help="folder for the demo's files")
    p.add_argument("--no-serve", action="store_true",
                   help="do not start the map server on the demo map afterwards")
    p.add_argument("--host", default="127.0.0.1")
    p.add_argument("--port", type=int, default=8000)
    p.set_defaults(func=cmd_demo)

    p = command("serve", help="serve maps as OGC API Features and pmcdt streams")
    p.add_argument("paths", nargs="+", metavar="PATH", help="GIS files (each layer: a collection)")
    p.add_argument("--host", default="127.0.0.1")
    p.add_argument("--port", type=int, default=8000)
    p.add_argument("--workers", type=int, default=None,
                   help="processes that encode maps (default: one per CPU; 0: threads of the "
                        "server process)")
    p.set_defaults(func=cmd_serve)
    _add_tiles_parser(sub)
    return parser


def cmd_tiles(args: argparse.Namespace) -> int:
    from .tiles import tiles

    opts = _read_options(args)
    if opts.pop("snap", None):
        raise ValueError("--snap is not available for tiles (snapping a border depends on "
                         "features beyond any tile): snap with pmcdt encode, or leave it out")
    t0 = time.perf_counter()
    res = tiles(args.input, args.output, zoom=args.zoom, tile_size=args.tile_size,
                scheduler=args.scheduler, archive=args.archive, profile=args.profile,
                budget=args.budget, **opts)
    t = res.tiling
    print(f"{args.input}: {res.features:,} features in {len(res.tiles):,} tiles of zoom "
          f"{t.zoom} ({t.size:,} cells a side)")
    print(f"  {res.grid}")
    if res.dropped:
        print(f"  dropped {len(res.dropped)} features: {res.dropped[:5]}")
    print(f"wrote {res.path}: {res.bytes:,} bytes of streams in {time.perf_counter() - t0:.1f} s")
    return 0


def _add_tiles_parser(sub) -> None:
    p = sub.add_parser("tiles", help="GIS file -> a quadtree of .pmcdt tiles, built on Dask")
    p.add_argument("input")
    p.add_argument("-o", "--output", required=True,
                   help="folder for {z}/{x}/{y}.pmcdt and tiles.json (the archive file with "
                        "--archive)")
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--zoom", type=int, help="cut the grid extent into 2^Z x 2^Z tiles")
    g.add_argument("--tile-size", type=int, help="tiles of this many grid cells a side")
    p.add_argument("--scheduler", help="address of a running Dask scheduler (default: a "
                                       "2-worker LocalCluster; 'inline': in this process)")
    p.add_argument("--archive", action="store_true", help="write one archive file")
    _add_read_options(p)
    p.add_argument("--profile", choices=["compact", "paper"], default="compact")
    p.add_argument("--budget", type=_budget, default="auto",
                   help="Steiner points allowed per segment (as pmcdt encode)")
    p.set_defaults(func=cmd_tiles)


def _join_negative_values(argv: list[str]) -> list[str]:
    """``--bbox -80,35,-78,36`` as ``--bbox=-80,35,-78,36``: argparse takes a value that starts
    with a dash for an option, and western or southern coordinates do."""
    out, i = [], 0
    while i < len(argv):
        a = argv[i]
        if a == "--bbox" and i + 1 < len(argv) and re.fullmatch(r"-[\d.][\d.,eE+-]*", argv[i + 1]):
            out.append(f"{a}={argv[i + 1]}")
            i += 2
            continue
        out.append(a)
        i += 1
    return out


def _plain_warnings(command: str, quiet: bool):
    """Warnings as one plain line each (``pmcdt encode: warning: ...``), or none."""
    def show(message, category, filename, lineno, file=None, line=None) -> None:
        if not quiet:
            text = " ".join(str(message).split())
            print(f"pmcdt {command}: warning: {text}", file=sys.stderr)

    return show


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    args = build_parser().parse_args(_join_negative_values(argv))
    with warnings.catch_warnings():
        warnings.simplefilter("default")  # each distinct warning once, not hidden
        warnings.showwarning = _plain_warnings(args.command, getattr(args, "quiet", False))
        try:
            return args.func(args)
        except MissingExtra as e:
            print(f"pmcdt {args.command} needs the {e.extra} extra: "
                  f"pip install 'pmcdt[{e.extra}]'", file=sys.stderr)
            return EXIT_USER_ERROR
        except (ValueError, OSError) as e:  # StreamError is a ValueError
            kind = "stream" if isinstance(e, StreamError) else "error"
            print(f"pmcdt {args.command}: {kind}: {' '.join(str(e).split())}", file=sys.stderr)
            return EXIT_USER_ERROR


if __name__ == "__main__":
    sys.exit(main())
