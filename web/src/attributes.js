// The ATTR section (docs/format.md section 7): the JSON table, checked as every decoder must
// (strict JSON, no number beyond a double's range, no integer literal beyond 2^53, nesting
// at most 64 deep, every value of a typed column of its type), by rows or by columns.

import {StreamError} from './errors.js';
import {readVarint, inflate} from './container.js';

/** Column types a table may name; the JSON values of any other are kept. */
export const COLUMN_TYPES = new Set(['float', 'datetime', 'date', 'bytes', 'int']);
export const MAX_DEPTH = 64;
const SAFE_INT = 2n ** 53n;
const utf8 = new TextDecoder('utf-8', {fatal: true, ignoreBOM: true}); // a BOM is kept, as in Python

/** The JSON text of ATTR: since 2.2 its inflated size (a varint) comes first. */
export function readAttributeText(payload, minor, limit) {
    let raw;
    if (minor < 2) {
        raw = inflate('ATTR', payload, {limit});
    } else {
        const [size, pos] = readVarint(payload, 0, 'ATTR', 'the attribute size');
        raw = inflate('ATTR', payload.subarray(pos), {size, limit});
    }
    try {
        return utf8.decode(raw);
    } catch (e) {
        throw new StreamError('ATTR', `not a valid attribute table (not UTF-8: ${e.message})`);
    }
}

/** {features, types} of an ATTR JSON text; a StreamError naming ATTR when it is not valid. */
export function parseTable(text) {
    try {
        const table = JSON.parse(text);
        checkJson(text);
        const out = readTable(table);
        for (const [name, kind] of Object.entries(out.types)) checkColumn(name, table.columns[name], kind);
        return out;
    } catch (e) {
        if (e instanceof StreamError) throw e;
        throw new StreamError('ATTR', `not a valid attribute table (${e.message})`);
    }
}

// Depth and number literals of a valid JSON text, in one pass.
function checkJson(text) {
    let depth = 0;
    for (let i = 0; i < text.length; i++) {
        const ch = text.charCodeAt(i);
        if (ch === 34) { // a string: skip it
            for (i++; text.charCodeAt(i) !== 34; i++) if (text.charCodeAt(i) === 92) i++;
        } else if (ch === 91 || ch === 123) {
            if (++depth > MAX_DEPTH) throw new Error(`JSON nested more than ${MAX_DEPTH} deep`);
        } else if (ch === 93 || ch === 125) {
            depth--;
        } else if (ch === 45 || (ch >= 48 && ch <= 57)) {
            let j = i;
            for (; j < text.length; j++) { // [-+0-9.eE]
                const d = text.charCodeAt(j);
                if (!((d >= 48 && d <= 57) || d === 45 || d === 43 || d === 46 || d === 101 || d === 69)) break;
            }
            const lit = text.slice(i, j);
            if (!Number.isFinite(Number(lit))) throw new Error(`the number ${lit.slice(0, 30)} is beyond a double's range`);
            const digits = lit.replace('-', '').length;
            // JSON has no leading zeros: 17 digits are beyond 2^53.
            if (!/[.eE]/.test(lit) && (digits > 16 || (digits === 16 && BigInt(lit.replace('-', '')) > SAFE_INT))) {
                throw new Error(`the integer ${lit.slice(0, 30)} is beyond 2^53 (a double does not hold it)`);
            }
            i = j - 1;
        }
    }
}

const isObject = (v) => v !== null && typeof v === 'object' && !Array.isArray(v);

function readTable(attrs) {
    if (!isObject(attrs)) throw new Error('the table is not an object');
    if ('features' in attrs) {
        const features = attrs.features;
        if (!Array.isArray(features) || !features.every((f) => isObject(f) && 'id' in f
            && (f.properties === undefined || isObject(f.properties)))) {
            throw new Error('features must be a list of {id, properties} objects');
        }
        return {features, types: {}};
    }
    for (const k of ['names', 'id_column', 'ids', 'columns']) {
        if (!(k in attrs)) throw new Error(`no member "${k}" (nor "features")`);
    }
    const {names, id_column: idColumn, ids, columns} = attrs;
    if (!Array.isArray(names) || !names.every((c) => typeof c === 'string') || new Set(names).size !== names.length) {
        throw new Error('names must be a list of distinct strings');
    }
    if (!(idColumn === null || (typeof idColumn === 'string' && names.includes(idColumn)))) {
        throw new Error('id_column must be null or one of names');
    }
    const keys = isObject(columns) ? Object.keys(columns) : null;
    const want = names.filter((c) => c !== idColumn);
    if (!Array.isArray(ids) || keys === null || keys.length !== want.length || !want.every((c) => keys.includes(c))) {
        throw new Error('columns must hold every name but id_column');
    }
    for (const c of keys) {
        if (!Array.isArray(columns[c]) || columns[c].length !== ids.length) {
            throw new Error(`column "${c}" is not a list of ${ids.length} values`);
        }
    }
    const given = attrs.types === undefined ? {} : attrs.types;
    if (!isObject(given) || !Object.entries(given).every(([c, t]) => keys.includes(c) && typeof t === 'string')) {
        throw new Error('types must map column names to type names');
    }
    const types = {};
    for (const [c, t] of Object.entries(given)) if (COLUMN_TYPES.has(t)) types[c] = t;
    const features = ids.map((id, k) => {
        const properties = {};
        for (const c of names) properties[c] = c === idColumn ? id : columns[c][k];
        return {id, properties};
    });
    return {features, types};
}

const DATE = /^([0-9]{4})-([0-9]{2})-([0-9]{2})$/;
const DATETIME = /^([0-9]{4})-([0-9]{2})-([0-9]{2})T([0-9]{2}):([0-9]{2}):([0-9]{2})(?:\.[0-9]{1,9})?(?:Z|[+-]([0-9]{2}):([0-9]{2}))?$/;
const HEX = /^(?:[0-9a-f]{2})*$/;
const DECIMAL = /^-?(?:0|[1-9][0-9]{0,19})$/;

function validDate(y, m, d) {
    const leap = (y % 4 === 0 && y % 100 !== 0) || y % 400 === 0;
    const days = [31, leap ? 29 : 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31];
    return y >= 1 && m >= 1 && m <= 12 && d >= 1 && d <= days[m - 1];
}

function ofType(v, kind) {
    if (kind === 'float') return typeof v === 'number' || v === 'Infinity' || v === '-Infinity';
    if (kind === 'int') return Number.isInteger(v) || (typeof v === 'string' && DECIMAL.test(v));
    if (typeof v !== 'string') return false;
    if (kind === 'bytes') return HEX.test(v);
    const m = (kind === 'date' ? DATE : DATETIME).exec(v);
    if (m === null) return false;
    const f = m.slice(1).filter((x) => x !== undefined).map(Number);
    if (!validDate(f[0], f[1], f[2])) return false;
    return kind === 'date' || (f[3] < 24 && f[4] < 60 && f[5] < 60 && (f.length < 7 || (f[6] < 24 && f[7] < 60)));
}

function checkColumn(name, values, kind) {
    for (let k = 0; k < values.length; k++) { // the message only for a value at fault
        const v = values[k];
        if (v !== null && !ofType(v, kind)) {
            throw new StreamError('ATTR', `not a valid attribute table (column "${name}" of type ${kind}: ` +
                `row ${k} holds ${JSON.stringify(v).slice(0, 60)})`);
        }
    }
}
