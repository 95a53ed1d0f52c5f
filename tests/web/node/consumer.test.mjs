// The npm package as a user gets it: `npm pack` of src/web holds exactly the package's files, and the tarball
// installed into an empty project (no network: it has no dependencies) imports by its package name and decodes.
//   node --test tests/web/node/consumer.test.mjs
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import { mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { after, test } from 'node:test';
import { fileURLToPath } from 'node:url';

const root = fileURLToPath(new URL('../../../', import.meta.url));
const web = join(root, 'src/web');
const work = mkdtempSync(join(tmpdir(), 'tdct-consumer-'));
after(() => rmSync(work, { recursive: true, force: true }));
const npm = (args, cwd) => execFileSync('npm', [...args, '--no-audit', '--no-fund', '--loglevel=error'], { cwd, encoding: 'utf8' });

test('npm pack ships the package files and nothing else', () => {
  const [pack] = JSON.parse(npm(['pack', '--json', '--pack-destination', work], web));
  const files = pack.files.map((f) => f.path).sort();
  assert.deepEqual(files, ['README.md', 'decoder.d.ts', 'decoder.js', 'gltf-transform.d.ts', 'gltf-transform.js',
                           'package.json', 'tdct_gltf.js', 'three.d.ts', 'three.js', 'viewer/index.html',
                           'viewer/viewer.js'].sort());
  const manifest = JSON.parse(readFileSync(join(web, 'package.json'), 'utf8'));
  assert.equal(manifest.name, 'gltf-tdct');
  assert.equal(manifest.type, 'module');
  assert.equal(manifest.license, 'MIT');
  assert.equal(pack.filename, `gltf-tdct-${manifest.version}.tgz`);
});

test('the installed tarball imports by name and decodes the golden stream', () => {
  const project = join(work, 'project');
  execFileSync('mkdir', ['-p', project]);
  writeFileSync(join(project, 'package.json'), JSON.stringify({ name: 'consumer', private: true, type: 'module' }));
  const { version } = JSON.parse(readFileSync(join(web, 'package.json'), 'utf8'));
  const tarball = join(work, `gltf-tdct-${version}.tgz`);  // made by the test above
  npm(['install', '--offline', tarball], project);
  writeFileSync(join(project, 'main.js'), `
    import { readFileSync } from 'node:fs';
    import { TDCTDecoder } from 'gltf-tdct/decoder';
    await TDCTDecoder.ready;
    const stream = new Uint8Array(readFileSync(process.argv[2]));
    const expected = readFileSync(process.argv[3]);
    const base = new Float32Array(36 * 3);
    for (let y = 0; y < 6; ++y) for (let x = 0; x < 6; ++x) base.set([Math.fround(x / 5), Math.fround(y / 5), 0], 3 * (y * 6 + x));
    const out = TDCTDecoder.decode(stream, base);
    console.log(JSON.stringify({ equal: Buffer.from(out.buffer).equals(expected),
      three: import.meta.resolve('gltf-tdct/three'), gltfTransform: import.meta.resolve('gltf-tdct/gltf-transform') }));
  `);
  const golden = join(root, 'tests/codec/golden');
  const r = JSON.parse(execFileSync('node', ['main.js', join(golden, 'golden_v1_0_grid.tdct'), join(golden, 'golden_v1_0_grid.f32')],
                                    { cwd: project, encoding: 'utf8' }));
  assert.equal(r.equal, true);
  assert.match(r.three, /node_modules\/gltf-tdct\/three\.js$/);
  assert.match(r.gltfTransform, /node_modules\/gltf-tdct\/gltf-transform\.js$/);
});
