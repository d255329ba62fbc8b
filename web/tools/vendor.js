// Copies the runtime dependency (robust-predicates' ES modules) from
// node_modules into web/vendor/, so that pmcdt.js imports it by a relative
// path: a page loads the decoder with a plain <script type="module">, with no
// import map and no bundler.  Runs as npm's postinstall (npm ci / npm install).
import {copyFileSync, mkdirSync, existsSync} from 'node:fs';
import {dirname, join} from 'node:path';
import {fileURLToPath} from 'node:url';

const root = join(dirname(fileURLToPath(import.meta.url)), '..');
const src = join(root, 'node_modules', 'robust-predicates');
const dst = join(root, 'vendor', 'robust-predicates');
if (!existsSync(src)) {
    console.error('vendor: node_modules/robust-predicates is missing; run npm ci first');
    process.exit(1);
}
mkdirSync(dst, {recursive: true});
for (const f of ['orient2d.js', 'incircle.js', 'util.js']) copyFileSync(join(src, 'esm', f), join(dst, f));
for (const f of ['LICENSE', 'package.json']) copyFileSync(join(src, f), join(dst, f));
console.log(`vendor: robust-predicates copied to ${dst}`);
