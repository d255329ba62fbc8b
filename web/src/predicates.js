// Exact predicates on grid points and the canonical in-circle test
// (docs/format.md section 3).
//
// Coordinates are integers in [0, 2^30), held exactly in doubles.  The signs
// come from Shewchuk's adaptive predicates (robust-predicates), which are
// exact for any double input that does not overflow or underflow: integers
// below 2^30 are far inside that range.  robust-predicates' orient2d has the
// opposite sign to the format's orient (it is written for a y-down screen),
// its incircle the same sign as the format's determinant.

import {orient2d} from '../vendor/robust-predicates/orient2d.js';
import {incircle} from '../vendor/robust-predicates/incircle.js';

// Shewchuk's error bounds for the floating-point stage (the differences of grid coordinates
// are exact): a determinant beyond them has the sign of the exact one.
const EPSILON = 2 ** -53;
const CCW_BOUND = (3 + 16 * EPSILON) * EPSILON;
const ICC_BOUND = (10 + 96 * EPSILON) * EPSILON;
const EXACT_INT = 2 ** 53;
const SMALL_DIFF = 2 ** 12;

/**
 * Sign of orient(p, q, r) = (qx-px)(ry-py) - (qy-py)(rx-px): > 0 when p, q, r
 * turn counter-clockwise.  Only the sign is meaningful.
 */
export function orient(px, py, qx, qy, rx, ry) {
    const l = (qx - px) * (ry - py), r = (qy - py) * (rx - px), det = l - r;
    const bound = CCW_BOUND * (Math.abs(l) + Math.abs(r));
    if (det > bound) return 1;
    if (-det > bound) return -1;
    // Integer products below 2^53 are exact, and so is their difference here (the filter
    // failed: l and r have one sign and lie within a factor 2, Sterbenz): collinear grid
    // points of moderate coordinates need no exact stage.
    if (Math.abs(l) < EXACT_INT && Math.abs(r) < EXACT_INT) return det > 0 ? 1 : det < 0 ? -1 : 0;
    return 0 - orient2d(px, py, qx, qy, rx, ry); // exact; 0 - x: never -0
}

/**
 * Sign of the in-circle determinant of section 3: for a counter-clockwise
 * (a, b, c), > 0 when d is strictly inside the circumcircle, 0 when cocircular.
 */
export function incircleSign(ax, ay, bx, by, cx, cy, dx, dy) {
    return incircle(ax, ay, bx, by, cx, cy, dx, dy);
}

function lexGreater(ax, ay, bx, by) {
    return ax > bx || (ax === bx && ay > by);
}

/**
 * The canonical in-circle test: is d inside the circumcircle of the
 * counter-clockwise triangle (a, b, c)?  Cocircular ties are broken by the
 * symbolic perturbation of section 3 (the lexicographically largest point is
 * lifted, then the next one).
 */
export function inCirclePerturbed(ax, ay, bx, by, cx, cy, dx, dy) {
    // The floating-point stage, inline (it decides almost every test).
    const adx = ax - dx, ady = ay - dy, bdx = bx - dx, bdy = by - dy, cdx = cx - dx, cdy = cy - dy;
    const bc = bdx * cdy, cb = cdx * bdy, ca = cdx * ady, ac = adx * cdy, ab = adx * bdy, ba = bdx * ady;
    const al = adx * adx + ady * ady, bl = bdx * bdx + bdy * bdy, cl = cdx * cdx + cdy * cdy;
    const det = al * (bc - cb) + bl * (ca - ac) + cl * (ab - ba);
    const bound = ICC_BOUND * ((Math.abs(bc) + Math.abs(cb)) * al + (Math.abs(ca) + Math.abs(ac)) * bl
        + (Math.abs(ab) + Math.abs(ba)) * cl);
    if (det > bound) return true;
    if (-det > bound) return false;
    // Differences below 2^12: every product and sum above is an integer below 2^52, so det is
    // exact (cocircular grid points, a rectilinear map's every quad, need no exact stage).
    const m = Math.max(Math.abs(adx), Math.abs(ady), Math.abs(bdx), Math.abs(bdy), Math.abs(cdx), Math.abs(cdy));
    const s = m < SMALL_DIFF ? det : incircle(ax, ay, bx, by, cx, cy, dx, dy);
    return s > 0 ? true : s < 0 ? false : cocircularInside(ax, ay, bx, by, cx, cy, dx, dy);
}

// The symbolic perturbation of section 3 for four cocircular points: the points taken from the
// lexicographically largest down (rank r: r of the others are larger), no allocation.
function cocircularInside(ax, ay, bx, by, cx, cy, dx, dy) {
    const ra = +lexGreater(bx, by, ax, ay) + +lexGreater(cx, cy, ax, ay) + +lexGreater(dx, dy, ax, ay);
    const rb = +lexGreater(ax, ay, bx, by) + +lexGreater(cx, cy, bx, by) + +lexGreater(dx, dy, bx, by);
    const rc = +lexGreater(ax, ay, cx, cy) + +lexGreater(bx, by, cx, cy) + +lexGreater(dx, dy, cx, cy);
    const rd = 6 - ra - rb - rc; // the ranks of four distinct points are 0, 1, 2, 3
    for (let r = 0; r < 4; r++) {
        if (rd === r) return false; // d itself is lifted: outside
        const o = rc === r ? orient(ax, ay, bx, by, dx, dy)
            : rb === r ? orient(ax, ay, dx, dy, cx, cy) : orient(dx, dy, bx, by, cx, cy);
        if (o !== 0) return o > 0;
        // Zero cannot happen for four distinct cocircular points; the rule loops on.
    }
    return false;
}

// ----- BigInt references (tests, and the rare exact paths of the decoder) -----

/** Exact orient(p, q, r) as a BigInt. */
export function orientBig(px, py, qx, qy, rx, ry) {
    const [PX, PY, QX, QY, RX, RY] = [px, py, qx, qy, rx, ry].map(BigInt);
    return (QX - PX) * (RY - PY) - (QY - PY) * (RX - PX);
}

/** Exact in-circle determinant of section 3 as a BigInt. */
export function incircleBig(ax, ay, bx, by, cx, cy, dx, dy) {
    const [AX, AY, BX, BY, CX, CY, DX, DY] = [ax, ay, bx, by, cx, cy, dx, dy].map(BigInt);
    const adx = AX - DX, ady = AY - DY, bdx = BX - DX, bdy = BY - DY, cdx = CX - DX, cdy = CY - DY;
    const al = adx * adx + ady * ady, bl = bdx * bdx + bdy * bdy, cl = cdx * cdx + cdy * cdy;
    return al * (bdx * cdy - cdx * bdy) + bl * (cdx * ady - adx * cdy) + cl * (adx * bdy - bdx * ady);
}
