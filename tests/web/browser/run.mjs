// The real-browser tests of the web package: Debian's chromium (headless, SwiftShader WebGL) driven by the pinned
// playwright-core, pages served from 127.0.0.1. For every compressed gltf_samples/ and ../shared/corpus output
// (default, --lod 3, --preset paper; skinned assets with keyed tracks, one with --bake-skin; both classic sequences), made here with the
// built converter: three.js + TDCTLoaderPlugin loads it and its morph attributes, base positions, indices and
// animation tracks equal bit for bit those of the `gltf-tdct decompress`ed file loaded with the plain GLTFLoader;
// one frame renders without WebGL errors; damaged streams reach the load's error callback without a page crash;
// a progressive (HTTP Range) load ends with the full values. Without ../shared/corpus the corpus part is skipped
// (a failure when CI is set).
//   node tests/web/browser/run.mjs CONVERTER WORK_DIR      (TDCT_THREE_DIR=.../node_modules/three: another three)
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import { existsSync, mkdirSync, readFileSync, realpathSync, rmSync, writeFileSync, mkdtempSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { basename, dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { createRequire } from 'node:module';
import { startServer } from './server.mjs';

const root = resolve(dirname(fileURLToPath(import.meta.url)), '../../..');
const [converter, workArg] = process.argv.slice(2);
if (!converter || !workArg) {
  console.error('usage: node run.mjs CONVERTER WORK_DIR');
  process.exit(1);
}
const work = resolve(workArg);
mkdirSync(work, { recursive: true });
const CHROMIUM = '/usr/bin/chromium';
const require = createRequire(join(root, 'src/web/package.json'));
let chromium;
try {
  ({ chromium } = require('playwright-core'));
} catch {
  console.error('playwright-core is not installed: run tests/web/install.sh');
  process.exit(1);
}
if (!existsSync(CHROMIUM)) {
  console.error(`${CHROMIUM} is missing: apt-get install chromium (.ci/install-deps)`);
  process.exit(1);
}
// Every wait is bounded; the whole run too.
const watchdog = setTimeout(() => { console.error('FAIL: the browser tests took over 8 minutes'); process.exit(1); }, 8 * 60e3);
const withTimeout = (promise, ms, what) => Promise.race([promise,
  new Promise((_, reject) => setTimeout(() => reject(new Error(`${what}: no answer in ${ms / 1000} s`)), ms).unref())]);

// --- the assets -------------------------------------------------------------------------------------------------
const samples = [
  'gltf_samples/SimpleMorph/SimpleMorph.gltf',
  'gltf_samples/AnimatedMorphCube/AnimatedMorphCube.gltf',
  'gltf_samples/AnimatedMorphSphere/AnimatedMorphSphere.gltf',
].map((p) => ({ input: join(root, p), variants: ['default', 'lod', 'paper'] }));
// A format 2.1 stream (a coded temporal basis) without the corpus too: the samples' defaults keep the DCT.
samples[2].variants.push('basis');
const corpusDir = join(root, '../shared/corpus');
const corpus = [
  { input: 'MorphStressTest/glTF/MorphStressTest.gltf', variants: ['default', 'lod', 'paper'] },
  { input: 'MorphPrimitivesTest/glTF/MorphPrimitivesTest.gltf', variants: ['default'] },
  { input: 'RobotExpressive/RobotExpressive.glb', variants: ['default', 'lod'] },  // skin + morph + tracks
  { input: 'CesiumMan/CesiumMan.glb', variants: ['default', 'bake'] },             // skinned: tracks; baked skin
  { input: 'Fox/Fox.glb', variants: ['default'] },                                 // skinned, 3 animations
  { input: 'SimpleSkin/SimpleSkin.gltf', variants: ['default'] },
  { input: 'classic/cow.glb', variants: ['default', 'lod'] },
  { input: 'classic/horse-gallop.glb', variants: ['default', 'paper'] },
].map((c) => ({ ...c, input: join(corpusDir, c.input) }));
const OPTIONS = { default: [], lod: ['--lod', '3'], paper: ['--preset', 'paper'], bake: ['--bake-skin'],
  basis: ['--transform', 'basis'] };
const cases = [...samples];
if (existsSync(corpusDir)) cases.push(...corpus);
else if (process.env.CI) {
  console.error(`FAIL: ${corpusDir} is missing and CI is set`);
  process.exit(1);
} else console.log(`SKIP corpus: ${corpusDir} is missing (gltf_samples only)`);

const files = [];
for (const c of cases) {
  const name = basename(c.input).replace(/\.(gltf|glb)$/, '');
  for (const v of c.variants) {
    const out = join(work, `${name}.${v}.glb`), plain = join(work, `${name}.${v}.plain.glb`);
    execFileSync(converter, ['compress', c.input, out, '--quiet', ...OPTIONS[v]], { stdio: 'inherit' });
    execFileSync(converter, ['decompress', out, plain], { stdio: 'inherit' });
    files.push({ label: `${name} ${v}`, name: `${name}.${v}.glb`, plain: `${name}.${v}.plain.glb`, path: out });
  }
}

// GLB helpers for the damaged copies: the JSON and where the BIN chunk starts.
function readGlb(path) {
  const bytes = readFileSync(path);
  const jsonLength = bytes.readUInt32LE(12);
  return { bytes, json: JSON.parse(bytes.subarray(20, 20 + jsonLength).toString()), bin: 20 + jsonLength + 8 };
}
function damaged(file, pick, label) {
  const { bytes, json, bin } = readGlb(file.path);
  const view = pick(json);
  if (view === undefined) return null;
  const bv = json.bufferViews[view];
  const copy = Buffer.from(bytes);
  copy[bin + (bv.byteOffset ?? 0) + Math.floor(bv.byteLength * 0.75)] ^= 0x5a;
  const name = file.name.replace('.glb', `.${label}.glb`);
  writeFileSync(join(work, name), copy);
  return name;
}
const motionView = (json) => json.meshes?.flatMap((m) => m.primitives).find((p) => p.extensions?.EXT_tdct_compression)
  ?.extensions.EXT_tdct_compression.bufferView;
const tracksView = (json) => json.animations?.find((a) => a.extensions?.EXT_tdct_compression)?.extensions.EXT_tdct_compression.bufferView;

// --- the browser ------------------------------------------------------------------------------------------------
// URL paths are the directories' absolute paths, so that the relative URIs the converter writes (textures of the
// inputs, relative to the work dir) resolve; only these directories are served.
const mounts = { [`${root}/`]: root, [`${work}/`]: work };
// The corpus under both its own path and the path through ../shared: the converter writes texture URIs relative to
// the latter, which may be a symbolic link (as in a CI checkout).
if (existsSync(corpusDir)) {
  mounts[`${realpathSync(corpusDir)}/`] = realpathSync(corpusDir);
  mounts[`${resolve(corpusDir)}/`] = realpathSync(corpusDir);
}
// TDCT_THREE_DIR: another copy of the three npm package to run the tests with (default: src/web's pinned one).
const threeDir = process.env.TDCT_THREE_DIR ? realpathSync(process.env.TDCT_THREE_DIR) : null;
if (threeDir) mounts[`${threeDir}/`] = threeDir;
const server = await startServer(mounts);
const profile = mkdtempSync(join(tmpdir(), 'tdct-chromium-'));
const browser = await withTimeout(chromium.launchPersistentContext(profile, {
  executablePath: CHROMIUM,
  headless: true,
  args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--disable-background-networking',
         '--disable-component-update', '--disable-sync', '--no-first-run', '--disable-quic'],
  timeout: 60e3,
}), 90e3, 'chromium launch');
let failures = 0, passes = 0;
// Runs one check's steps; a timeout or exception fails that check and the run goes on.
const attempt = async (what, fn) => {
  try {
    await fn();
  } catch (e) {
    check(false, `${what}: ${e.message}`);
  }
};
const check = (ok, what) => {
  if (ok) ++passes;
  else ++failures;
  console.log(`${ok ? 'ok  ' : 'FAIL'} ${what}`);
};
try {
  const page = browser.pages()[0] ?? await browser.newPage();
  page.setDefaultTimeout(60e3);
  const pageErrors = [];
  page.on('pageerror', (e) => pageErrors.push(String(e)));
  page.on('console', (m) => { if (m.type() === 'error') pageErrors.push(m.text()); });
  await page.goto(`${server.url}${root}/tests/web/browser/harness.html${threeDir ? `?three=${encodeURIComponent(`${threeDir}/`)}` : ''}`);
  console.log(`three ${await page.evaluate(async () => (await import('three')).REVISION)}`);
  await page.waitForFunction(() => window.harnessReady === true, null, { timeout: 30e3 });
  const call = (fn, args, what) => withTimeout(page.evaluate(([f, a]) => window.harness[f](...a), [fn, args]), 60e3, what);

  await attempt('decoder in a worker', async () => {
    const r = await call('decodeInWorker', [], 'decoder in a worker');
    check(r.equal === true, `gltf-tdct/decoder in a module worker: ${r.floats} floats of the golden stream ` +
                            `bit-exact with the native decoder ${r.error ?? ''}`);
  });

  for (const f of files) {
    const url = `${work}/${f.name}`, plain = `${work}/${f.plain}`;
    try {
      const r = await call('compare', [url, plain, true], f.label);
      const compressed = readGlb(f.path).json;
      const hasMotion = motionView(compressed) !== undefined, hasTracks = tracksView(compressed) !== undefined;
      const ok = r.problemCount === 0 && r.meshes > 0 && (!hasMotion || (r.primitivesDecoded > 0 && r.nonzeroMorph > 0)) &&
                 (!hasTracks || r.trackFloats > 0) && r.render.glError === 0 && r.render.shaderErrors.length === 0 &&
                 r.render.litPixels > 0;
      check(ok, `${f.label}: ${r.meshes} meshes, ${r.primitivesDecoded} TDCT primitives (levels ${JSON.stringify(r.levels)}), ` +
                `${r.morphFloats} morph floats (${r.nonzeroMorph} nonzero), ${r.uvFloats} uv floats, ${r.tracks} tracks (${r.trackFloats} floats) ` +
                `bit-exact vs decompress; frame: glError ${r.render.glError}, ${r.render.litPixels} lit pixels` +
                (r.problemCount ? `\n     ${r.problems.join('\n     ')}` : ''));
    } catch (e) {
      check(false, `${f.label}: ${e.message}`);
    }
  }

  // Damaged streams: a flipped byte in a motion stream and in a track stream.
  const withMotion = files.find((f) => f.label === 'AnimatedMorphSphere default');
  const withTracks = files.find((f) => tracksView(readGlb(f.path).json) !== undefined);
  for (const [file, pick, label] of [[withMotion, motionView, 'bad-motion'], [withTracks, tracksView, 'bad-tracks']]) {
    if (!file) continue;
    const name = damaged(file, pick, label);
    await attempt(name, async () => {
      const r = await call('loadExpectingError', [`${work}/${name}`], name);
      check(!r.loaded && /EXT_tdct_compression/.test(r.message), `${name}: the load fails: ${r.message}`);
    });
  }
  const truncated = files.find((f) => f.label === 'AnimatedMorphCube default');
  {
    const { bytes } = readGlb(truncated.path);
    const name = truncated.name.replace('.glb', '.truncated.glb');
    writeFileSync(join(work, name), bytes.subarray(0, bytes.length - 40));
    await attempt(name, async () => {
      const r = await call('loadExpectingError', [`${work}/${name}`], name);
      check(!r.loaded, `${name}: a truncated file fails: ${r.message}`);
    });
  }
  check(await withTimeout(page.evaluate(() => 6 * 7), 10e3, 'page alive') === 42, 'the page survived the damaged files');

  // Progressive loading over HTTP Range requests. Files whose streams have one layer (the default model search
  // codes few-target morph assets with one-frame blocks: one band, nothing to refine) load in one update; at least
  // one file must load coarse to fine.
  let coarseToFine = 0;
  for (const label of ['AnimatedMorphSphere default', 'AnimatedMorphSphere paper', 'cow default', 'MorphStressTest lod',
                       'MorphStressTest paper', 'RobotExpressive default']) {
    const f = files.find((x) => x.label === label);
    if (!f) continue;
    await attempt(`progressive ${label}`, async () => {
    const r = await call('progressive', [`${work}/${f.name}`, `${work}/${f.plain}`], `progressive ${label}`);
    const layers = r.updates[0]?.layers ?? 0;
    // The first layers must show a coarser animation, unless what comes after them is a few bytes (RobotExpressive's
    // three small face streams end the file: the later layers hold almost nothing to refine).
    const coarserExpected = r.updates[0] && r.updates[0].total - r.updates[0].bytes >= 64;
    const ok = r.problemCount === 0 && r.updates.length === layers && layers >= 1 &&
               r.updates.at(-1).bytes === r.updates.at(-1).total && (!coarserExpected || r.firstDiffersFromFull);
    if (ok && coarserExpected && layers > 1) ++coarseToFine;
    check(ok, `progressive ${label}: ${r.updates.length} updates over ${layers} layers, first at ${r.updates[0]?.bytes} of ` +
              `${r.updates[0]?.total} bytes (coarser: ${r.firstDiffersFromFull}), final values bit-exact` +
              (r.problemCount ? `\n     ${r.problems.join('\n     ')}` : ''));
    });
  }
  check(coarseToFine > 0, `progressive: ${coarseToFine} file(s) loaded coarse to fine (a first view before the whole file)`);
  // A server without Range support: the progressive load falls back to one ordinary load.
  await attempt('progressive without Range', async () => {
    const f = files.find((x) => x.label === 'AnimatedMorphSphere default');
    const r = await call('progressive', [`${work}/${f.name}?norange`, `${work}/${f.plain}`], 'progressive without Range');
    check(r.problemCount === 0 && r.updates.length === 1 && r.updates[0].bytes === r.updates[0].total,
          `progressive ${f.label} from a server without Range: ${r.updates.length} update, values bit-exact` +
          (r.problemCount ? `\n     ${r.problems.join('\n     ')}` : ''));
  });

  // The viewer: a ?url= load (progressive), its stats against the file's own JSON, the LOD switch, a screenshot.
  const viewerFile = files.find((x) => x.label === 'RobotExpressive lod') ?? files.find((x) => x.label === 'AnimatedMorphSphere lod');
  {
    const viewer = await browser.newPage({ viewport: { width: 1100, height: 640 } });
    viewer.on('pageerror', (e) => pageErrors.push(`viewer: ${e}`));
    viewer.setDefaultTimeout(60e3);
    await viewer.goto(`${server.url}${root}/src/web/viewer/index.html?url=${encodeURIComponent(`${work}/${viewerFile.name}`)}`);
    await viewer.waitForFunction(() => ['loaded', 'error'].includes(document.body.dataset.state), null, { timeout: 60e3 });
    const stats = await withTimeout(viewer.evaluate(() => ({ state: document.body.dataset.state,
      error: document.getElementById('error').textContent, ...window.viewerStats })), 10e3, 'viewer stats');
    const { json, bytes } = readGlb(viewerFile.path);
    const motionBytes = json.meshes.flatMap((m) => m.primitives).map((p) => p.extensions?.EXT_tdct_compression?.bufferView)
      .filter((v) => v !== undefined).reduce((a, v) => a + json.bufferViews[v].byteLength, 0);
    const layers = Math.max(...json.meshes.flatMap((m) => m.primitives)
      .map((p) => p.extensions?.EXT_tdct_compression?.layerByteOffsets?.length ?? 0));
    const sum = Object.values(stats.parts ?? {}).reduce((a, b) => a + b, 0);
    check(stats.state === 'loaded' && sum === bytes.length && stats.parts.motion === motionBytes && stats.parts.json > 0 &&
          stats.parts.dracoBase > 0 && stats.decodeMs > 0 && stats.primitives.length > 0 &&
          stats.primitives.every((p) => p.layersDecoded === p.layerCount) && stats.layersArrived.length === layers &&
          stats.layersArrived.at(-1).bytes === bytes.length && stats.lodLevels >= 2,
          `viewer ${viewerFile.label}: ${stats.state} ${stats.error}; parts ${JSON.stringify(stats.parts)} sum ${sum} of ${bytes.length} B; ` +
          `decode ${stats.decodeMs?.toFixed(1)} ms; ${stats.layersArrived.length} of ${layers} layers arrived; ${stats.lodLevels} LOD levels`);
    await viewer.selectOption('#lod', String(stats.lodLevels - 1));
    check(await viewer.evaluate(() => window.viewerStats.lod) === stats.lodLevels - 1, 'viewer: the LOD switch selects the coarsest level');
    await viewer.selectOption('#lod', '0');
    await viewer.waitForTimeout(1500);  // a moment of animation
    const shot = join(work, 'viewer.png');
    await viewer.screenshot({ path: shot, timeout: 30e3 });
    if (process.env.TDCT_VIEWER_SCREENSHOT) writeFileSync(process.env.TDCT_VIEWER_SCREENSHOT, readFileSync(shot));
    check(readFileSync(shot).length > 10000, `viewer screenshot ${shot}`);
    // Opening files (what a drop does): a .gltf with its .bin, and a GLB.
    execFileSync(converter, ['compress', join(root, 'gltf_samples/AnimatedMorphCube/AnimatedMorphCube.gltf'),
                             join(work, 'cube-files.gltf'), '--quiet']);
    for (const paths of [[join(work, 'cube-files.gltf'), join(work, 'cube-files.bin')], [join(work, 'AnimatedMorphSphere.lod.glb')]]) {
      await viewer.setInputFiles('#file', paths);
      await viewer.waitForFunction((name) => window.viewerStats?.name === name && ['loaded', 'error'].includes(document.body.dataset.state),
                                   basename(paths[0]), { timeout: 60e3 });
      const s2 = await viewer.evaluate(() => ({ state: document.body.dataset.state, error: document.getElementById('error').textContent,
                                               ...window.viewerStats }));
      const size = readFileSync(paths[0]).length;
      const bufferBytes = paths.length > 1 ? readFileSync(paths[1]).length : 0;
      const sum = Object.values(s2.parts ?? {}).reduce((a, b) => a + b, 0);
      check(s2.state === 'loaded' && s2.primitives.length > 0 && s2.parts.motion > 0 &&
            (paths.length > 1 ? s2.parts.json === size && sum <= size + bufferBytes : sum === size),
            `viewer, opened ${paths.map((p) => basename(p)).join(' + ')}: ${s2.state} ${s2.error}; parts ${JSON.stringify(s2.parts)}`);
    }
    await viewer.close();
  }

  // Expected: the damaged files' errors; older three.js releases log an error for the animation channels that
  // target MSFT_lod level nodes, which are outside every scene (the same for the decompressed files).
  const unexpected = pageErrors.filter((e) =>
    !/EXT_tdct_compression|Failed to load resource|PropertyBinding: Trying to update node for track: .*_LOD\d/.test(e));
  check(unexpected.length === 0, `no unexpected page errors${unexpected.length ? `: ${unexpected.slice(0, 5).join(' | ')}` : ''}`);
} finally {
  await browser.close().catch(() => {});
  await server.close();
  rmSync(profile, { recursive: true, force: true });
  clearTimeout(watchdog);
}
console.log(`${passes} passed, ${failures} failed`);
process.exit(failures ? 1 : 0);
