"""Pictures of decoded maps: the paper's figures 5-9 in one drawing.

Faces are filled (one colour per feature, white outside every feature), map
edges drawn bold, the other triangulation edges thin and dashed, Steiner points
marked.  PNG or SVG, chosen by the file name; ``bbox`` (in CRS units) zooms in.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .codec import DecodedMap
from .extras import need


def render(dm: DecodedMap, path: str | Path, bbox: tuple[float, float, float, float] | None = None,
           width_px: int = 1600, title: str | None = None) -> Path:
    """Draw `dm` into `path` (.png or .svg).

    Parameters
    ----------
    dm : DecodedMap
    path : str or Path
        Output file; the suffix selects the format.
    bbox : (xmin, ymin, xmax, ymax), optional
        Region to show, in the map's CRS units; default: the whole map.
    width_px : int
        Width of a PNG in pixels.
    title : str, optional

    Returns
    -------
    Path
    """
    matplotlib = need("matplotlib", "render", "pmcdt.render")
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection, PolyCollection

    path = Path(path)
    if path.suffix.lower() not in (".png", ".svg"):
        raise ValueError(f"render: output must be .png or .svg, got {path.name!r}")
    xy = dm.grid.to_crs_coords(dm.points)
    tri = np.asarray(dm.triangles)
    face = np.asarray(dm.triangle_face)
    keep = np.ones(len(tri), dtype=bool)
    if bbox is not None:
        x0, y0, x1, y1 = bbox
        if not (x0 < x1 and y0 < y1):
            raise ValueError(f"render: empty bbox {bbox}")
        txy = xy[tri]
        keep = ((txy[..., 0].max(1) >= x0) & (txy[..., 0].min(1) <= x1)
                & (txy[..., 1].max(1) >= y0) & (txy[..., 1].min(1) <= y1))
    else:
        x0, y0 = xy.min(axis=0)
        x1, y1 = xy.max(axis=0)
    aspect = (y1 - y0) / (x1 - x0) if x1 > x0 else 1.0
    fig_w = width_px / 100
    fig, ax = plt.subplots(figsize=(fig_w, max(2.0, min(3 * fig_w, fig_w * aspect))), dpi=100)

    palette = plt.get_cmap("tab20")
    colours = np.where(face[:, None] >= 0, np.asarray(palette((face % 20) / 19.0)), 1.0)
    colours[face < 0] = (1.0, 1.0, 1.0, 1.0)
    ax.add_collection(PolyCollection(xy[tri[keep]], facecolors=colours[keep], edgecolors="none",
                                     alpha=0.55))

    edges = np.asarray(dm.edges)
    is_map = np.asarray(dm.edge_is_map)
    used = np.zeros(len(dm.points), dtype=bool)
    used[tri[keep].ravel()] = True
    show = used[edges[:, 0]] & used[edges[:, 1]]
    thin = xy[edges[show & ~is_map]]
    bold = xy[edges[show & is_map]]
    ax.add_collection(LineCollection(thin, colors="0.45", linewidths=0.3, linestyles="dashed"))
    ax.add_collection(LineCollection(bold, colors="black", linewidths=1.1))
    st = np.flatnonzero(dm.is_steiner & used)
    ax.scatter(xy[st, 0], xy[st, 1], s=9, c="crimson", marker="o", zorder=3,
               label=f"Steiner points ({len(st)})")
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    n_steiner = int(dm.is_steiner.sum())
    ax.set_title(title or f"{len(dm.features)} features, {len(tri)} triangles, "
                          f"{int(is_map.sum())} map edges, {n_steiner} Steiner points")
    if len(st):
        ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path
