// Load time in the browser of a TDCT-compressed file (three.js + TDCTLoaderPlugin, Draco base through DRACOLoader)
// against the gltfpack file of the same animation (`gltfpack -cc -af 0`, three's MeshoptDecoder): fetch + parse and
// decode + upload (one rendered frame), same page, same run, loads interleaved; median of RUNS after 2 warm-ups each.
// Headless Debian chromium with SwiftShader (software WebGL), files served gzip-encoded from 127.0.0.1, on loopback
// and on an emulated 20 Mbit/s network.
//   node tests/bench/web/load_bench.mjs CONVERTER GLTFPACK [RUNS] [--write tests/bench/results/web_load.md]
import { execFileSync } from 'node:child_process';
import { existsSync, mkdtempSync, readFileSync, rmSync, statSync, writeFileSync } from 'node:fs';
import { gzipSync } from 'node:zlib';
import { createRequire } from 'node:module';
import { tmpdir } from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { startServer } from '../../web/browser/server.mjs';

const root = resolve(dirname(fileURLToPath(import.meta.url)), '../../..');
const args = process.argv.slice(2);
const writeAt = args.indexOf('--write');
const output = writeAt >= 0 ? args.splice(writeAt, 2)[1] : null;
const [converter, gltfpack, runsArg] = args;
if (!converter || !gltfpack) {
  console.error('usage: node load_bench.mjs CONVERTER GLTFPACK [RUNS] [--write FILE.md]');
  process.exit(1);
}
const runs = Number(runsArg ?? 9);
const { chromium } = createRequire(join(root, 'src/web/package.json'))('playwright-core');
const work = mkdtempSync(join(tmpdir(), 'tdct-web-bench-'));
const assets = [
  { name: 'Cow', input: join(root, '../shared/corpus/classic/cow.glb') },
  { name: 'AnimatedMorphSphere', input: join(root, 'gltf_samples/AnimatedMorphSphere/AnimatedMorphSphere.gltf') },
].filter((a) => existsSync(a.input) || console.log(`skip ${a.name}: ${a.input} is missing`));
for (const a of assets) {
  a.tdct = join(work, `${a.name}.tdct.glb`);
  a.meshopt = join(work, `${a.name}.gltfpack.glb`);
  execFileSync(converter, ['compress', a.input, a.tdct, '--quiet']);
  execFileSync(gltfpack, ['-i', a.input, '-o', a.meshopt, '-cc', '-af', '0'], { stdio: 'ignore' });
}
const server = await startServer({ [`${root}/`]: root, [`${work}/`]: work }, { gzip: true });
const profile = mkdtempSync(join(tmpdir(), 'tdct-chromium-'));
const browser = await chromium.launchPersistentContext(profile, {
  executablePath: '/usr/bin/chromium', headless: true, timeout: 60e3,
  args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--disable-background-networking',
         '--disable-component-update', '--disable-sync', '--no-first-run', '--disable-quic'],
});
const median = (xs) => { const s = [...xs].sort((a, b) => a - b); return s[Math.floor(s.length / 2)]; };
const rows = [];
try {
  const page = browser.pages()[0] ?? await browser.newPage();
  page.setDefaultTimeout(60e3);
  await page.goto(`${server.url}${root}/tests/bench/web/load.html`);
  await page.waitForFunction(() => window.benchReady === true, null, { timeout: 30e3 });
  const version = browser.browser()?.version() ?? '';
  // Loopback, then a throttled network (Chromium's own emulation through CDP: 20 Mbit/s down, 20 ms latency).
  const cdp = await page.context().newCDPSession(page);
  await cdp.send('Network.enable');
  const networks = [
    { name: 'loopback', conditions: { offline: false, latency: 0, downloadThroughput: -1, uploadThroughput: -1 } },
    { name: '20 Mbit/s, 20 ms', conditions: { offline: false, latency: 20, downloadThroughput: 20e6 / 8, uploadThroughput: 20e6 / 8 } },
  ];
  for (const network of networks) {
  await cdp.send('Network.emulateNetworkConditions', network.conditions);
  for (const a of assets) {
    const samples = { tdct: [], meshopt: [] };
    for (let r = -2; r < runs; ++r)
      for (const kind of r % 2 ? ['tdct', 'meshopt'] : ['meshopt', 'tdct']) {  // alternate who goes first
        const t = await page.evaluate(([u, k]) => window.loadOnce(u, k), [`${a[kind]}`, kind]);
        if (r >= 0) samples[kind].push(t);
      }
    for (const kind of ['tdct', 'meshopt']) {
      const s = samples[kind];
      rows.push({ network: network.name, asset: a.name, kind, bytes: statSync(a[kind]).size,
                  gzipBytes: gzipSync(readFileSync(a[kind]), { level: 9 }).length, morphTargets: s[0].morphTargets,
                  fetch: median(s.map((x) => x.fetch)), parse: median(s.map((x) => x.parse)),
                  upload: median(s.map((x) => x.upload)), total: median(s.map((x) => x.total)),
                  min: Math.min(...s.map((x) => x.total)), max: Math.max(...s.map((x) => x.total)) });
    }
  }
  }
  const f = (x) => x.toFixed(1);
  const table = ['| network | asset | file | bytes | gzip -9 bytes (sent) | morph targets | fetch ms | parse+decode ms | upload ms | total ms (median) | total min-max |',
                 '|---|---|---|---|---|---|---|---|---|---|---|',
                 ...rows.map((r) => `| ${r.network} | ${r.asset} | ${r.kind === 'tdct' ? 'gltf-tdct compress (TDCTLoaderPlugin + DRACOLoader)' : 'gltfpack -cc -af 0 (MeshoptDecoder)'} | ${r.bytes} | ${r.gzipBytes} | ${r.morphTargets} | ${f(r.fetch)} | ${f(r.parse)} | ${f(r.upload)} | ${f(r.total)} | ${f(r.min)}-${f(r.max)} |`)];
  console.log(table.join('\n'));
  if (output) {
    writeFileSync(output, `# Load time in the browser: gltf-tdct vs gltfpack (meshopt)

Command: \`node tests/bench/web/load_bench.mjs build/converter/gltf-tdct tests/bench/competitors/node_modules/.bin/gltfpack ${runs} --write ${output}\`
(tests/bench/competitors/install.sh installs gltfpack ${'1.3.0'}; src/web: three 0.187.0, playwright-core.)

Headless Debian Chromium ${version} with SwiftShader (software WebGL), files served gzip-encoded (level 9, compressed
once before the timed loads, as a web server would serve gltfpack's output) from 127.0.0.1, one page, the
two files of each asset loaded alternately, ${runs} timed loads each after 2 warm-ups; medians. fetch: the
whole file as an ArrayBuffer; parse+decode: GLTFLoader.parseAsync (Draco base in DRACOLoader's worker, TDCT motion
and tracks in the embedded wasm decoder / meshopt in MeshoptDecoder); upload: one rendered frame (animations at
0.1 s), waited for with readPixels. Network: loopback, then Chromium's network emulation (CDP
Network.emulateNetworkConditions: 20 Mbit/s down, 20 ms latency). Our file: \`gltf-tdct compress IN OUT\` (defaults). gltfpack keeps every key
(\`-af 0\`) and quantizes the morph targets (int16). The machine has 2 cores shared with other builds: the numbers
are noisy (see min-max).

${table.join('\n')}
`);
    console.log(`wrote ${output}`);
  }
} finally {
  await browser.close().catch(() => {});
  await server.close();
  rmSync(profile, { recursive: true, force: true });
  rmSync(work, { recursive: true, force: true });
}
