// Copies what the viewer page loads (the page, the decoder, its sources and
// the vendored robust-predicates modules) into src/pmcdt/server/static/, the
// directory the server serves at /static.  The copy is checked in, so an
// installed pmcdt serves the viewer without node; tests/test_viewer.py fails
// when it is stale.  Run it with `npm run static` in web/.
//
//   node tools/build_static.js          # copy (and delete files no longer shipped)
//   node tools/build_static.js --check  # exit 1, listing the differences, if stale
import {copyFileSync, existsSync, mkdirSync, readFileSync, readdirSync, rmSync, statSync} from 'node:fs';
import {dirname, join, relative} from 'node:path';
import {fileURLToPath} from 'node:url';

const web = join(dirname(fileURLToPath(import.meta.url)), '..');
const dest = join(web, '..', 'src', 'pmcdt', 'server', 'static');
const check = process.argv.includes('--check');

const files = ['index.html', 'viewer.js', 'viewer.css', 'pmcdt.js',
    ...readdirSync(join(web, 'src')).filter((f) => f.endsWith('.js')).sort().map((f) => `src/${f}`),
    ...['orient2d.js', 'incircle.js', 'util.js', 'LICENSE'].map((f) => `vendor/robust-predicates/${f}`)];

const missing = files.filter((f) => !existsSync(join(web, f)));
if (missing.length) {
    console.error(`build_static: missing ${missing.join(', ')} (run npm ci in web/ first)`);
    process.exit(1);
}

function listed(dir) {
    if (!existsSync(dir)) return [];
    return readdirSync(dir).flatMap((f) => {
        const p = join(dir, f);
        return statSync(p).isDirectory() ? listed(p) : [relative(dest, p)];
    });
}

const differ = files.filter((f) => !existsSync(join(dest, f)) ||
    !readFileSync(join(web, f)).equals(readFileSync(join(dest, f))));
const extra = listed(dest).filter((f) => !files.includes(f.split('\\').join('/')) && !f.endsWith('.py'));
if (check) {
    if (differ.length || extra.length) {
        console.error(`build_static: ${dest} is stale: ${[...differ, ...extra.map((f) => `extra ${f}`)].join(', ')}` +
            '; run node tools/build_static.js');
        process.exit(1);
    }
    console.log('build_static: up to date');
} else {
    for (const f of differ) {
        mkdirSync(dirname(join(dest, f)), {recursive: true});
        copyFileSync(join(web, f), join(dest, f));
    }
    for (const f of extra) rmSync(join(dest, f));
    console.log(`build_static: ${differ.length} of ${files.length} files updated in ${dest}` +
        (extra.length ? `, ${extra.length} removed` : ''));
}
