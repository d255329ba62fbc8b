// The canonical triangulation of a stream's nodes (docs/format.md section 3), shared by the
// single-level decoder and the progressive one: Delaunay first, then the constraints put in.
import {StreamError} from './errors.js';
import {delaunay} from './delaunay.js';
import {constrain} from './constrained.js';
import {vertexHalfedges} from './regions.js';

/** Delaunay of the nodes with its vertex-to-half-edge table; a failure names `section`. */
export function delaunayMesh(X, Y, section) {
    let mesh;
    try {
        mesh = delaunay(X, Y);
    } catch (e) {
        throw new StreamError(section, `the nodes do not triangulate: ${e.message}`);
    }
    const {triangles, halfedges} = mesh;
    return {triangles, halfedges, vertices: vertexHalfedges(triangles, halfedges, X.length)};
}

/** `constrain` on a `delaunayMesh` (kept current); a failure names `section` and `what`. */
export function constrainMesh(X, Y, mesh, pairs, section, what) {
    try {
        return constrain(X, Y, mesh.triangles, mesh.halfedges, pairs, mesh.vertices.vhe);
    } catch (e) {
        throw new StreamError(section, `${what} do not fit the nodes: ${e.message}`);
    }
}
