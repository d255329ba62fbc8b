// The one error type of the decoder: a stream that is corrupt, truncated,
// foreign or inconsistent.  `section` names the section at fault (or
// "container"), like the Python reference decoder's StreamError.

export class StreamError extends Error {
    /**
     * @param {string} section  HEAD, NODE, EDGE, CONS, FACE, ATTR, END or "container"
     * @param {string} message
     */
    constructor(section, message) {
        const s = section.trim();
        super(`pmcdt stream, section ${s}: ${message}`);
        this.name = 'StreamError';
        this.section = s;
    }
}

/** Throws a StreamError naming `section` unless `ok`. */
export function require(section, ok, message) {
    if (!ok) throw new StreamError(section, message);
}
