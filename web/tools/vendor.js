// Copies the runtime dependencies (robust-predicates' and fflate's ES modules) from
// node_modules into web/vendor/, so that pmcdt.js imports it by a relative
// path: a page loads the decoder with a plain <script type="module">, with no
// import map and no bundler.  Runs as npm's postinstall (npm ci / npm install).
import {copyFileSync, mkdirSync, existsSync} from 'node:fs';
import {basename, dirname, join} from 'node:path';
import {fileURLToPath} from 'node:url';

const root = join(dirname(fileURLToPath(import.meta.url)), '..');
// package: files (from its folder) to copy.  fflate's package.json is left out: it declares no
// module type, and web/package.json's "type": "module" then applies to its ES module.
const PACKAGES = {
    'robust-predicates': ['esm/orient2d.js', 'esm/incircle.js', 'esm/util.js', 'LICENSE', 'package.json'],
    'fflate': ['esm/browser.js', 'LICENSE'],
};
for (const [name, files] of Object.entries(PACKAGES)) {
    const src = join(root, 'node_modules', name), dst = join(root, 'vendor', name);
    if (!existsSync(src)) {
        console.error(`vendor: node_modules/${name} is missing; run npm ci first`);
        process.exit(1);
    }
    mkdirSync(dst, {recursive: true});
    for (const f of files) copyFileSync(join(src, f), join(dst, basename(f)));
    console.log(`vendor: ${name} copied to ${dst}`);
}
