// Turns run_competitors.sh's results.jsonl into tests/bench/results/competitors.md, one rate-distortion plot per
// asset (rd_<asset>.svg, hand-written SVG) beside it, and the headline (also at the end of the markdown).
// usage: node make_table.mjs results.jsonl "revision and machine" run.json OUT_DIR HEADLINE.txt REPO [README_TABLE.md]
//   > competitors.md   (README_TABLE.md: the README's Results table, regenerated from the same rows)
//   run.json: {decoderStartupUs, nodeVersion, duplicates: [[path, asset]...]}; OUT_DIR gets rd_*.svg;
//   REPO: paths under it are shown relative to it.
import { readFileSync, writeFileSync } from 'node:fs';
import { join, relative } from 'node:path';

const [resultsPath, provenance, runPath, outDir, headlinePath, repo, readmeTablePath] = process.argv.slice(2);
const parsed = readFileSync(resultsPath, 'utf8').trim().split('\n').map((line) => JSON.parse(line));
// "kind" rows: what asset_kind.mjs found in the input (morph=, other=, skin=, animations=)
const kinds = new Map(parsed.filter((r) => r.tool === 'kind').map((r) => [r.asset, r.kind]));
const allRows = parsed.filter((r) => r.tool !== 'kind');
const run = runPath ? JSON.parse(readFileSync(runPath, 'utf8')) : { duplicates: [] };
const rows = allRows.filter((r) => !r.failed);
const assets = [...new Set(allRows.map((r) => r.asset))];
const shown = (p) => (repo && p.startsWith(repo + '/') ? relative(repo, p) : p);

const pct = (x) => (x === undefined ? '-' : x < 0.001 && x > 0 ? x.toExponential(1) : x.toFixed(4));
const int = (x) => x.toLocaleString('en-US');
const bytes = (r) => r.compare.b.bytes;
const gz = (r) => r.gzipBytes;
const animated = (r) => r.compare.animated.overall;
const keyframes = (r) => r.compare.keyframes.overall;
const ms = (us) => (us === null || us === undefined ? '-' : us >= 100000 ? (us / 1000).toFixed(0) : (us / 1000).toFixed(1));
const msf = (m) => (m === null || m === undefined ? '-' : m >= 100 ? m.toFixed(0) : m.toFixed(1));
const times = (x) => (x === null || x === undefined || !isFinite(x) ? '-' : `${x >= 10 ? x.toFixed(0) : x.toFixed(2)}×`);
const geomean = (xs) => (xs.length ? Math.exp(xs.reduce((s, x) => s + Math.log(x), 0) / xs.length) : null);
const vpOf = (r) => /-vp (\d+)$/.exec(r.setting)?.[1];
// our reference row (default preset, the flags every row of ours uses) and the paper preset's tool name
const OURS = '(no flags)';
const isDef = (r) => r.setting === OURS;
const PAPER = 'gltf-tdct-paper';
const hasMorph = (asset) => /morph=1/.test(kinds.get(asset) ?? '');
const hasOther = (asset) => /other=1/.test(kinds.get(asset) ?? '');
const isCache = (asset) => /cache=1/.test(kinds.get(asset) ?? '');
const bpfvFile = (r) => r.compare.animated.bpfvFile;

function flags(r) {
  const f = r.compare.flags, out = [];
  if (f.targetsDropped) out.push(`${f.targetsDropped} prim. lost targets`);
  if (f.channelsDropped) out.push(`${f.channelsDropped} channels dropped`);
  if (f.keyframesResampled) out.push('keys resampled');
  if (!r.compare.matchedByPrimitive) out.push('meshes merged');
  const uncompared = r.compare.animated.primitives.filter((p) => !p.compared).length;
  if (uncompared) out.push(`${uncompared} prim. not compared`);
  return out.join(', ') || 'none';
}

// Our size at a given animated rmse: log(bytes) interpolated linearly in log(rmse) along the lower envelope
// of our points. Above our largest rmse, our coarsest point (smaller error) bounds it; below the smallest: null.
function oursAt(points, rmse, size, form = animated) {
  const sorted = points.map((p) => ({ e: form(p).rmsePercent, b: size(p) })).filter((p) => p.e > 0)
    .sort((x, y) => x.e - y.e);
  const envelope = sorted.filter((p, i) => sorted.slice(0, i).every((q) => q.b > p.b));
  if (!envelope.length || rmse < envelope[0].e) return null;
  const last = envelope[envelope.length - 1];
  if (rmse >= last.e) return { bytes: last.b, bound: true };
  for (let i = 0; i + 1 < envelope.length; ++i) {
    const lo = envelope[i], hi = envelope[i + 1];
    if (rmse < lo.e || rmse > hi.e) continue;
    const s = (Math.log(rmse) - Math.log(lo.e)) / (Math.log(hi.e) - Math.log(lo.e));
    return { bytes: Math.exp(Math.log(lo.b) + s * (Math.log(hi.b) - Math.log(lo.b))), bound: false };
  }
  return null;
}

const ratio = (ours, theirs) => (ours ? `${ours.bound ? '≤ ' : ''}${(ours.bytes / theirs).toFixed(2)}` : 'n/a');
const of = (asset, tool) => rows.filter((r) => r.asset === asset && r.tool === tool);
const competitors = (asset) => rows.filter((r) => r.asset === asset && r.tool !== 'input' && r.tool !== 'gltf-tdct' && r.tool !== PAPER);

// Our rmse / the paper preset's at equal bpfv_file: both curves reduced to their lower envelope (smallest rmse for
// a given rate), log(rmse) interpolated linearly in log(bpfv) on each; the ratio is taken at every point of either
// curve that lies in the bpfv range both cover, and at a paper point above our largest bpfv with our finest point
// (fewer bytes and that rmse: an upper bound, counted as such); the geometric mean of those ratios is the figure.
function rdEnvelope(points) {
  const sorted = points.map((p) => ({ x: bpfvFile(p), y: animated(p).rmsePercent })).filter((p) => p.x > 0 && p.y > 0)
    .sort((a, b) => a.x - b.x || a.y - b.y);
  return sorted.filter((p, i) => sorted.slice(0, i).every((q) => q.y > p.y));
}
function rdAt(env, x) {
  if (!env.length || x < env[0].x || x > env[env.length - 1].x) return null;
  if (env.length === 1) return env[0].y;
  for (let i = 0; i + 1 < env.length; ++i) {
    const lo = env[i], hi = env[i + 1];
    if (x < lo.x || x > hi.x) continue;
    const s = (Math.log(x) - Math.log(lo.x)) / (Math.log(hi.x) - Math.log(lo.x));
    return Math.exp(Math.log(lo.y) + s * (Math.log(hi.y) - Math.log(lo.y)));
  }
  return env[env.length - 1].y;
}
function paperRatio(asset) {
  const a = rdEnvelope(of(asset, 'gltf-tdct')), b = rdEnvelope(of(asset, PAPER));
  if (!a.length || !b.length) return null;
  const at = new Map();  // bpfv -> { r: ratio, bound }
  for (const p of b) {
    const y = rdAt(a, p.x);
    if (y !== null) at.set(p.x, { r: y / p.y, bound: false });
    else if (p.x > a[a.length - 1].x) at.set(p.x, { r: a[a.length - 1].y / p.y, bound: true });
  }
  for (const q of a) {
    const y = rdAt(b, q.x);
    if (y !== null && !at.has(q.x)) at.set(q.x, { r: q.y / y, bound: false });
  }
  const used = [...at.values()];
  if (!used.length) return { gm: null, n: 0 };
  const ratios = used.map((u) => u.r);
  return { gm: geomean(ratios), min: Math.min(...ratios), max: Math.max(...ratios), n: used.length,
    bounds: used.filter((u) => u.bound).length, lo: Math.min(...at.keys()), hi: Math.max(...at.keys()) };
}
const paperCell = (asset) => {
  if (!hasMorph(asset)) return 'no morph targets';
  const p = paperRatio(asset);
  return p?.gm ? `${p.bounds === p.n ? '≤ ' : ''}${p.gm.toFixed(3)}` : 'n/a (no overlap)';
};

// Headline for one asset and one size measure: geometric mean over gltfpack's -vp points of our size at its
// animated rmse / its size; points below our finest rmse are left out, points above our coarsest count with our
// coarsest size (an upper bound on our ratio).
function headline(asset, size) {
  const ours = of(asset, 'gltf-tdct');
  const res = { ratios: [], bounds: 0, uncovered: 0, flags: new Set() };
  for (const g of of(asset, 'gltfpack').filter(vpOf)) {
    const o = oursAt(ours, animated(g).rmsePercent, size);
    if (flags(g) !== 'none') res.flags.add(flags(g));
    if (!o) { res.uncovered++; continue; }
    res.ratios.push(o.bytes / size(g));
    if (o.bound) res.bounds++;
  }
  res.gm = geomean(res.ratios);
  return res;
}

// ---------------------------------------------------------------- rate-distortion plot (SVG)
const esc = (s) => String(s).replace(/&/g, '&amp;').replace(/</g, '&lt;').replace(/>/g, '&gt;');
const fmtBytes = (b) => (b >= 1e6 ? `${+(b / 1e6).toPrecision(3)} MB` : b >= 1e3 ? `${+(b / 1e3).toPrecision(3)} kB` : `${b} B`);
const fmtPct = (p) => `${+p.toPrecision(2)}`;
function logTicks(lo, hi) {
  const ticks = [];
  const decades = Math.log10(hi / lo);
  const mults = decades > 3 ? [1] : decades > 1.2 ? [1, 2, 5] : [1, 1.5, 2, 3, 5, 7];
  for (let k = Math.floor(Math.log10(lo)) - 1; k <= Math.ceil(Math.log10(hi)); ++k)
    for (const m of mults) { const v = m * 10 ** k; if (v >= lo * 0.999 && v <= hi * 1.001) ticks.push(v); }
  return ticks;
}
function rdPlot(asset) {
  const W = 720, H = 460, L = 78, R = 240, T = 40, B = 56;
  const ours = of(asset, 'gltf-tdct').filter((r) => /--target-error/.test(r.setting));
  const paper = of(asset, PAPER);
  const packs = of(asset, 'gltfpack').filter(vpOf).sort((a, b) => vpOf(a) - vpOf(b));
  const meshopt = of(asset, 'gltf-transform').filter((r) => r.setting === 'meshopt');
  const draco = of(asset, 'gltf-transform').filter((r) => r.setting === 'draco');
  const all = [...ours, ...paper, ...packs, ...meshopt, ...draco].filter((r) => animated(r).rmsePercent > 0);
  if (!all.length) return null;
  const xs = all.flatMap((r) => [bytes(r), gz(r)]), ys = all.map((r) => animated(r).rmsePercent);
  let [x0, x1] = [Math.min(...xs) / 1.15, Math.max(...xs) * 1.15], [y0, y1] = [Math.min(...ys) / 1.3, Math.max(...ys) * 1.3];
  if (x1 / x0 < 2) { const c = Math.sqrt(x0 * x1); x0 = c / 1.5; x1 = c * 1.5; }
  if (y1 / y0 < 3) { const c = Math.sqrt(y0 * y1); y0 = c / 2; y1 = c * 2; }
  const px = (x) => L + ((Math.log(x) - Math.log(x0)) / (Math.log(x1) - Math.log(x0))) * (W - L - R);
  const py = (y) => H - B - ((Math.log(y) - Math.log(y0)) / (Math.log(y1) - Math.log(y0))) * (H - T - B);
  const s = [];
  s.push(`<svg xmlns="http://www.w3.org/2000/svg" width="${W}" height="${H}" viewBox="0 0 ${W} ${H}" font-family="sans-serif" font-size="12">`);
  s.push(`<rect width="${W}" height="${H}" fill="white"/>`);
  s.push(`<text x="${L}" y="22" font-size="15" font-weight="bold">${esc(asset)}: size vs animated rmse (log-log)</text>`);
  for (const t of logTicks(x0, x1)) {
    s.push(`<line x1="${px(t).toFixed(1)}" y1="${T}" x2="${px(t).toFixed(1)}" y2="${H - B}" stroke="#e4e4e4"/>`);
    s.push(`<text x="${px(t).toFixed(1)}" y="${H - B + 16}" text-anchor="middle">${fmtBytes(t)}</text>`);
  }
  for (const t of logTicks(y0, y1)) {
    s.push(`<line x1="${L}" y1="${py(t).toFixed(1)}" x2="${W - R}" y2="${py(t).toFixed(1)}" stroke="#e4e4e4"/>`);
    s.push(`<text x="${L - 6}" y="${(py(t) + 4).toFixed(1)}" text-anchor="end">${fmtPct(t)}</text>`);
  }
  s.push(`<rect x="${L}" y="${T}" width="${W - L - R}" height="${H - T - B}" fill="none" stroke="#333"/>`);
  s.push(`<text x="${(L + W - R) / 2}" y="${H - 14}" text-anchor="middle">bytes (file + external files; log scale)</text>`);
  s.push(`<text transform="translate(18 ${(T + H - B) / 2}) rotate(-90)" text-anchor="middle">animated rmse, % of bbox diagonal (log)</text>`);
  const marker = (shape, x, y, color, hollow) => {
    const fill = hollow ? 'white' : color;
    if (shape === 'circle') return `<circle cx="${x.toFixed(1)}" cy="${y.toFixed(1)}" r="4" fill="${fill}" stroke="${color}" stroke-width="1.5"/>`;
    if (shape === 'square') return `<rect x="${(x - 4).toFixed(1)}" y="${(y - 4).toFixed(1)}" width="8" height="8" fill="${fill}" stroke="${color}" stroke-width="1.5"/>`;
    if (shape === 'diamond') return `<path d="M${x.toFixed(1)} ${(y - 5.5).toFixed(1)}l5.5 5.5l-5.5 5.5l-5.5 -5.5z" fill="${fill}" stroke="${color}" stroke-width="1.5"/>`;
    return `<path d="M${x.toFixed(1)} ${(y - 5.5).toFixed(1)}l5.5 9.5h-11z" fill="${fill}" stroke="${color}" stroke-width="1.5"/>`;
  };
  const series = [
    { label: 'gltf-tdct --target-error sweep', rs: ours.sort((a, b) => animated(b).rmsePercent - animated(a).rmsePercent), color: '#d62728', shape: 'circle', line: true,
      tag: (r) => r.setting.replace('--target-error ', '') },
    ...(paper.length ? [{ label: 'gltf-tdct --preset paper', rs: paper.sort((a, b) => animated(b).rmsePercent - animated(a).rmsePercent), color: '#ff7f0e', shape: 'square', line: true,
      tag: (r) => /--step ([\d.]+)/.exec(r.setting)?.[1] ?? 'step /255' }] : []),
    { label: 'gltfpack -cc -af 0 -vp 10/12/14', rs: packs, color: '#1f77b4', shape: 'square', line: true, tag: (r) => `vp${vpOf(r)}` },
    { label: 'gltf-transform meshopt', rs: meshopt, color: '#2ca02c', shape: 'diamond', line: false },
    { label: 'gltf-transform draco', rs: draco, color: '#9467bd', shape: 'triangle', line: false },
  ];
  for (const { rs, color, shape, line, tag } of series) {
    const pts = rs.filter((r) => animated(r).rmsePercent > 0);
    for (const [size, dash, hollow] of [[gz, '5 4', true], [bytes, '', false]]) {
      if (line && pts.length > 1)
        s.push(`<polyline fill="none" stroke="${color}" stroke-width="${dash ? 1.2 : 2}"${dash ? ` stroke-dasharray="${dash}"` : ''} points="${
          pts.map((r) => `${px(size(r)).toFixed(1)},${py(animated(r).rmsePercent).toFixed(1)}`).join(' ')}"/>`);
      for (const r of pts) s.push(marker(shape, px(size(r)), py(animated(r).rmsePercent), color, hollow));
    }
    if (tag) for (const r of pts)
      s.push(`<text x="${(px(bytes(r)) + 6).toFixed(1)}" y="${(py(animated(r).rmsePercent) - 6).toFixed(1)}" font-size="10" fill="${color}">${esc(tag(r))}</text>`);
  }
  let ly = T + 8;
  for (const { label, rs, color, shape, line } of series) {
    const f = rs.length ? flags(rs[0]) : 'none';
    if (line) s.push(`<line x1="${W - R + 14}" y1="${ly}" x2="${W - R + 40}" y2="${ly}" stroke="${color}" stroke-width="2"/>`);
    s.push(marker(shape, W - R + 27, ly, color, false));
    s.push(`<text x="${W - R + 48}" y="${ly + 4}">${esc(label)}</text>`);
    if (!rs.length) s.push(`<text x="${W - R + 48}" y="${ly + 18}" font-size="10">(no output)</text>`);
    else if (f !== 'none') s.push(`<text x="${W - R + 48}" y="${ly + 18}" font-size="10">(compare: ${esc(f)})</text>`);
    ly += 36;
  }
  s.push(`<text x="${W - R + 14}" y="${ly + 4}" font-size="11">filled, solid: raw bytes</text>`);
  s.push(`<text x="${W - R + 14}" y="${ly + 20}" font-size="11">hollow, dashed: gzip -9 bytes</text>`);
  s.push(`<text x="${W - R + 14}" y="${ly + 36}" font-size="11">labels: --target-error %,</text>`);
  s.push(`<text x="${W - R + 14}" y="${ly + 52}" font-size="11">paper --step %, -vp bits</text>`);
  s.push('</svg>');
  const file = `rd_${asset.replace(/[^A-Za-z0-9_.-]/g, '_')}.svg`;
  writeFileSync(join(outDir, file), s.join('\n') + '\n');
  return file;
}

// ---------------------------------------------------------------- markdown
const out = [];
out.push('# Competitors on the animated corpus (morph-target and skinned)');
out.push('');
out.push(`Generated by \`tests/bench/competitors/run_competitors.sh\` at ${provenance}, Node ${run.nodeVersion ?? '?'}. Tools: our`);
out.push('plain `gltf-tdct compress` (no flags: static and skinned meshes are Draco-coded too, with precisions from the error');
out.push('budget) and a `--target-error` sweep; our `--preset paper` (its default');
out.push('step and `--step 0.2/0.05/0.01`) on assets with morph targets; npm `gltfpack` 1.3.0 (the WebAssembly build, run');
out.push('by Node) with `-cc -af 0` (keeps every keyframe; default `-vp` is 14), `gltf-transform meshopt` and');
out.push('`gltf-transform draco` (`@gltf-transform/cli` 4.5.1, default options).');
out.push('Every output is measured by `gltf-tdct compare IN OUT --json` (docs METRICS.md): **animated** = positions as a');
out.push('glTF loader shows them at the input\'s keyframe times (node transforms, weights, skinning); **key-frame** = frame 0');
out.push('base, frame t+1 = base + target t. rmse = mean over frames of the vertex rmse, max = largest vertex error, both in %');
out.push('of the frame-0 bounding-box diagonal; bytes = file + external buffers/images; gzip = zlib level 9 (`gzip -9`) of the file and');
out.push('of each external file. "compare flags" are compare\'s own: targets dropped, channels dropped, keyframes resampled,');
out.push('meshes merged (not matched primitive by primitive), primitives not compared.');
out.push('"ours / X" = our size at the same rmse (log-linear interpolation of our --target-error sweep,');
out.push('envelope of the points; "≤" when X\'s rmse is above our coarsest point, so our coarsest, more accurate, point');
out.push('bounds our size) divided by X\'s size, raw and both gzipped, at the animated rmse and (last column) at the');
out.push('key-frame-form rmse; n/a when X\'s rmse is below every point we produced. Below 1 = we are smaller.');
out.push('');
out.push('## Assets');
out.push('');
out.push('| asset | source | content (asset_kind.mjs) | paper preset sweep |');
out.push('|---|---|---|---|');
for (const asset of assets) out.push(`| ${asset} | \`${shown(allRows.find((r) => r.asset === asset && r.tool === 'input')?.source ?? '?')}\` | ` +
  `${kinds.get(asset) ?? '?'} | ` +
  `${hasMorph(asset) ? 'yes' : 'no: no morph targets (the paper\'s codec is for vertex animations)'} |`);
if (run.duplicates?.length) {
  out.push('');
  out.push('Also found, same content (file and external files) as an asset above, so measured once: ' +
    run.duplicates.map(([p, a]) => `\`${shown(p)}\` (= ${a})`).join(', ') + '.');
}
const failed = allRows.filter((r) => r.failed);
if (failed.length) {
  out.push('');
  out.push('Failed (no output measured): ' + failed.map((r) => `${r.asset} ${r.tool} \`${r.setting}\`` +
    (r.failed === 'compare' ? ' (compare failed on the output)' : ' (tool exited with an error)')).join(', ') + '.');
}
out.push('');
out.push('## Summary (animated evaluation)');
out.push('');
out.push('| asset | input B | ours B | ours rmse % | ours max % | tool | setting | B | gzip B | rmse % | max % | ours / X | ours / X (gzip) | same, key-frame rmse (gzip) | compare flags on X |');
out.push('|---|---:|---:|---:|---:|---|---|---:|---:|---:|---:|---:|---:|---:|---|');
for (const asset of assets) {
  const input = of(asset, 'input')[0];
  const ours = of(asset, 'gltf-tdct');
  const def = ours.find(isDef);
  if (!input || !def) continue;
  for (const g of competitors(asset)) {
    out.push(`| ${asset} | ${int(input.compare.a.bytes)} | ${int(bytes(def))} | ${pct(animated(def).rmsePercent)} | ` +
      `${pct(animated(def).maxErrorPercent)} | ${g.tool} | \`${g.setting}\` | ${int(bytes(g))} | ${int(g.gzipBytes)} | ` +
      `${pct(animated(g).rmsePercent)} | ${pct(animated(g).maxErrorPercent)} | ` +
      `${ratio(oursAt(ours, animated(g).rmsePercent, bytes), bytes(g))} | ` +
      `${ratio(oursAt(ours, animated(g).rmsePercent, gz), g.gzipBytes)} | ` +
      `${ratio(oursAt(ours, keyframes(g).rmsePercent, gz, keyframes), g.gzipBytes)} | ${flags(g)} |`);
  }
}

out.push('');
out.push('## Rate-distortion plots');
out.push('');
out.push('Size (raw and gzip -9) against animated rmse, both axes logarithmic: our `--target-error` sweep and gltfpack\'s');
out.push('`-vp 10/12/14` as lines, meshopt and draco as points.');
out.push('');
for (const asset of assets) { const f = rdPlot(asset); out.push(f ? `- [${asset}](${f})` : `- ${asset}: nothing to plot`); }

out.push('');
out.push('## Speed (same run)');
out.push('');
const startupMs = run.decoderStartupUs ? (run.decoderStartupUs / 1000).toFixed(0) : '?';
out.push('Wall time of one command, median of 3 runs, on the machine above while other jobs may share it (not the');
out.push('codec benchmark of METRICS.md, which reports vertex-frames per second). **encode** = the command that wrote the');
out.push('output: `gltf-tdct compress IN OUT --quiet`, `gltfpack -i IN -o OUT ...` (npm WebAssembly build, so Node start-up');
out.push('and a WebAssembly gltfpack, slower than the native binary), `gltf-transform meshopt|draco IN OUT` (CLI start-up');
out.push('included). **decode** = reading the compressed file and writing a plain .glb: ours `gltf-tdct decompress OUT DEC.glb`');
out.push('(Draco base mesh + TDCT motion to float accessors); the others `node decode_gltf_transform.mjs OUT DEC.glb`');
out.push('(glTF-Transform NodeIO with the npm `meshoptimizer` / `draco3dgltf` decoders, writes the .glb without');
out.push('EXT_meshopt_compression / KHR_draco_mesh_compression, quantized attributes kept). That wall time includes Node');
out.push(`start-up, module loading and decoder set-up (${startupMs} ms measured alone, \`--load-only\`), which a web page pays`);
out.push('differently, so the script also reports **read in-process** = `io.read()` alone with the decoders ready (median of');
out.push('3 reads in one process; it includes glTF-Transform parsing the document, not only the meshopt/Draco decoder). No');
out.push('in-process number exists for ours here: the "read / ours" column divides by our whole-command decode time, which');
out.push(`favours the competitor. Ratios are X / ours (above 1 = slower than ours); ours = the default preset (\`${OURS}\`).`);
out.push('');
out.push('| asset | tool | setting | encode ms | encode / ours | decode ms | decode / ours | read in-process ms | read / ours decode |');
out.push('|---|---|---|---:|---:|---:|---:|---:|---:|');
const speedRatios = new Map();
for (const asset of assets) {
  const def = of(asset, 'gltf-tdct').find(isDef);
  if (!def) continue;
  out.push(`| ${asset} | gltf-tdct | \`${def.setting}\` | ${ms(def.encodeUs)} | 1 | ${ms(def.decodeUs)} | 1 | - | - |`);
  for (const g of competitors(asset)) {
    const read = g.decodeInProcess?.readMs;
    const e = g.encodeUs / def.encodeUs, d = g.decodeUs ? g.decodeUs / def.decodeUs : null, rd = read ? (read * 1000) / def.decodeUs : null;
    const key = `${g.tool} \`${g.setting}\``;
    if (!speedRatios.has(key)) speedRatios.set(key, { e: [], d: [], rd: [] });
    const acc = speedRatios.get(key);
    acc.e.push(e); if (d) acc.d.push(d); if (rd) acc.rd.push(rd);
    out.push(`| ${asset} | ${g.tool} | \`${g.setting}\` | ${ms(g.encodeUs)} | ${times(e)} | ` +
      `${g.decodeFailed ? 'decode failed' : ms(g.decodeUs)} | ${times(d)} | ${msf(read)} | ${times(rd)} |`);
  }
}
out.push('');
out.push('Geometric mean over the assets of the ratios above:');
out.push('');
out.push('| tool | setting | encode / ours | decode / ours | read in-process / ours decode |');
out.push('|---|---|---:|---:|---:|');
for (const [key, acc] of speedRatios)
  out.push(`| ${key.replace(' `', ' | `')} | ${times(geomean(acc.e))} | ${times(geomean(acc.d))} | ${times(geomean(acc.rd))} |`);

out.push('');
out.push('## Every output');
for (const asset of assets) {
  const list = allRows.filter((r) => r.asset === asset && r.tool !== 'input');
  const input = of(asset, 'input')[0];
  if (!input) continue;
  const a = animated(input), k = keyframes(input);
  out.push('');
  out.push(`### ${asset}: ${int(input.compare.a.bytes)} B, animated V*F = ${int(a.vertexFrames)}, key-frame V*F = ${int(k.vertexFrames)}`);
  out.push('');
  out.push('| tool | setting | B | gzip B | bpfv file | animated rmse % | max % | KG % | key-frame rmse % | max % | encode ms | decode ms | flags |');
  out.push('|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|');
  for (const r of list) {
    if (r.failed) { out.push(`| ${r.tool} | \`${r.setting}\` | failed |  |  |  |  |  |  |  |  |  | ${r.failed === 'compare' ? 'compare failed' : 'tool failed'} |`); continue; }
    out.push(`| ${r.tool} | \`${r.setting}\` | ${int(bytes(r))} | ${int(r.gzipBytes)} | ${r.compare.animated.bpfvFile.toFixed(3)} | ` +
      `${pct(animated(r).rmsePercent)} | ${pct(animated(r).maxErrorPercent)} | ${pct(animated(r).kgPercent)} | ` +
      `${pct(keyframes(r).rmsePercent)} | ${pct(keyframes(r).maxErrorPercent)} | ${ms(r.encodeUs)} | ${ms(r.decodeUs)} | ${flags(r)} |`);
  }
}

// ---------------------------------------------------------------- whole files against gltfpack (issue 16)
const partNames = ['json', 'geometry', 'motion', 'tracks', 'images', 'other'];
const noImages = (r) => bytes(r) - (r.parts?.images ?? 0);
const noImagesGz = (r) => gz(r) - (r.parts?.gzip?.images ?? 0);
const partsCell = (r, g) => (r.parts ? partNames.map((k) => {
  const v = g ? r.parts.gzip[k] : r.parts[k];
  return v ? int(v) : '0';
}).join(' / ') : '-');
const wholeRatios = { raw: [], gz: [], rawNoImg: [], gzNoImg: [] };
const wholeRows = [], partRows = [], wholeCells = new Map();
const wholeRatioOf = new Map();  // asset -> its four whole-file ratios (raw, gzip, raw and gzip images apart)
for (const asset of assets) {
  const input = of(asset, 'input')[0], def = of(asset, 'gltf-tdct').find(isDef);
  const g = of(asset, 'gltfpack').find((r) => r.setting === '-cc -af 0');
  const ours = of(asset, 'gltf-tdct');
  if (!input || !def || !g) continue;
  const e = animated(g).rmsePercent;
  const at = (size) => oursAt(ours, e, size);
  const sameImages = (input.parts?.images ?? 0) === (g.parts?.images ?? -1) && (def.parts?.images ?? 0) === (g.parts?.images ?? -1);
  const ratios = [];  // this asset's four ratios, null where there is none
  const cells = [[bytes, bytes(g), 'raw'], [gz, gz(g), 'gz'], [noImages, noImages(g), 'rawNoImg'], [noImagesGz, noImagesGz(g), 'gzNoImg']]
    .map(([size, theirs, key]) => {
      ratios.push(null);
      if ((key === 'rawNoImg' || key === 'gzNoImg') && !sameImages) return 'images differ';
      const o = at(size);
      if (o) wholeRatios[key].push((ratios[ratios.length - 1] = o.bytes / theirs));
      return ratio(o, theirs);
    });
  wholeCells.set(asset, cells);
  wholeRatioOf.set(asset, ratios);
  wholeRows.push(`| ${asset} | ${int(input.compare.a.bytes)} | ${int(gz(input))} | ${int(input.parts?.json ?? 0)} | ${int(bytes(def))} | ${int(gz(def))} | ` +
    `${int(def.parts?.json ?? 0)} | ${pct(animated(def).rmsePercent)} | ${int(bytes(g))} | ${int(gz(g))} | ${int(g.parts?.json ?? 0)} | ${pct(e)} | ` +
    `${cells.join(' | ')} |`);
  // The sweep point a user would pick to match gltfpack: the smallest of ours at or below its rmse.
  const match = ours.filter((r) => animated(r).rmsePercent <= e).sort((a, b) => bytes(a) - bytes(b))[0];
  for (const [label, r] of [['input', input], ['ours (no flags)', def], ...(match ? [[`ours \`${match.setting}\` (≤ gltfpack rmse)`, match]] : []), ['gltfpack -cc -af 0', g]])
    partRows.push(`| ${asset} | ${label} | ${int(bytes(r))} | ${pct(animated(r).rmsePercent)} | ${partsCell(r, false)} | ${partsCell(r, true)} |`);
}
out.push('');
out.push('## Whole files against gltfpack -cc -af 0');
out.push('');
out.push('Plain `gltf-tdct compress` (no flags) against `gltfpack -cc -af 0` (its defaults, every keyframe kept), whole');
out.push('files. "ours / gltfpack" = our size at gltfpack\'s animated rmse (log-linear along our sweep\'s envelope: no flags');
out.push('and `--target-error 0.2 ... 0.002`; "≤" when gltfpack\'s rmse is above our coarsest point) divided by gltfpack\'s');
out.push('size: raw/raw and gzip -9/gzip -9, then the same with the images taken out of both sides (their bytes, and their');
out.push('gzip bytes from file_parts.py) where neither tool touches them (same image bytes in input, ours and gltfpack).');
out.push('The targets of issue 16: at most 0.8 on every asset, at most 0.6 as the geometric mean.');
out.push('');
out.push('| asset | input B | input gzip | input JSON B | ours B | ours gzip | ours JSON B | ours rmse % | gltfpack B | gltfpack gzip | gltfpack JSON B | gltfpack rmse % | ours / gltfpack raw | gzip | raw, images apart | gzip, images apart |');
out.push('|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|');
for (const row of wholeRows) out.push(row);
const gmCell = (xs) => (xs.length ? `**${geomean(xs).toFixed(3)}** (${xs.length}; ${xs.filter((x) => x <= 0.8).length} ≤ 0.8)` : 'n/a');
out.push(`| **geometric mean** (assets; of which ≤ 0.8) | | | | | | | | | | | | ${gmCell(wholeRatios.raw)} | ${gmCell(wholeRatios.gz)} | ${gmCell(wholeRatios.rawNoImg)} | ${gmCell(wholeRatios.gzNoImg)} |`);
out.push('');
out.push('Bytes by part (file_parts.py: json / geometry / motion / tracks / images / other; geometry = mesh attributes,');
out.push('indices, inverse bind matrices and Draco streams; motion = morph targets and our motion streams; tracks = sampler');
out.push('data and our track streams; a meshopt view counts its compressed bytes), raw and gzip -9 of each part alone:');
out.push('');
out.push('| asset | file | B | rmse % | raw by part | gzip by part |');
out.push('|---|---|---:|---:|---|---|');
for (const row of partRows) out.push(row);
const wholeLine = `whole files, ours (no flags sweep) / gltfpack -cc -af 0 at its rmse: raw ${geomean(wholeRatios.raw)?.toFixed(3) ?? 'n/a'}, ` +
  `gzip ${geomean(wholeRatios.gz)?.toFixed(3) ?? 'n/a'}; images apart: raw ${geomean(wholeRatios.rawNoImg)?.toFixed(3) ?? 'n/a'}, gzip ${geomean(wholeRatios.gzNoImg)?.toFixed(3) ?? 'n/a'}`;
out.push('');
out.push(`**${wholeLine}** (geometric means).`);

// ---------------------------------------------------------------- headline (last)
out.push('');
out.push('## Headline: ours / gltfpack at equal or lower rmse, and ours / paper preset at equal bpfv');
out.push('');
out.push('Per asset: for each gltfpack `-cc -af 0 -vp 10/12/14` point, our size at its animated rmse (log-linear in both');
out.push('size and rmse along our sweep\'s envelope) divided by its size; the geometric mean over the points our curve covers.');
out.push('A point above our coarsest rmse counts with our coarsest size (we are more accurate there, so the ratio is an');
out.push('upper bound, "≤"); a point below our finest rmse is left out. Raw: file bytes; gzip: gzip -9 of both. Then the');
out.push('geometric mean over the assets that have at least one point. Below 1 = we are smaller.');
out.push('"ours / paper rmse": our animated rmse divided by the `--preset paper` rmse at equal bpfv_file (whole output file;');
out.push('both curves reduced to their envelope, log(rmse) linear in log(bpfv) on each, the ratio taken at every point of');
out.push('either curve inside the bpfv range both cover, geometric mean of those; a paper point above our largest bpfv counts');
out.push('with our finest point, which is smaller and at least that accurate: "≤" when every ratio used is such a bound; n/a');
out.push('when the paper curve lies below our smallest bpfv). Below 1 = we are more accurate at the same');
out.push('size. Skinned assets without morph targets have no paper-preset analogue (the paper\'s codec is for vertex');
out.push('animations; `--preset paper` leaves their tracks to the same track coder).');
out.push('');
out.push('| asset | ours / gltfpack (raw) | ours / gltfpack (gzip) | -vp points used | of which ≤ bounds | compare flags on gltfpack | ours / paper rmse at equal bpfv | (min-max, points, bpfv range) |');
out.push('|---|---:|---:|---:|---:|---|---:|---|');
const hl = [];
const gmRaw = [], gmGz = [], gmPaper = [], gmPaperInterp = [];
const cacheRaw = [], cacheGz = [];  // issue 11's vertex-cache set: the classic corpus and the generated kinds
for (const asset of assets) {
  const raw = headline(asset, bytes), gzp = headline(asset, gz);
  if (raw.gm !== null) gmRaw.push(raw.gm);
  if (gzp.gm !== null) gmGz.push(gzp.gm);
  if (isCache(asset) && raw.gm !== null) cacheRaw.push(raw.gm);
  if (isCache(asset) && gzp.gm !== null) cacheGz.push(gzp.gm);
  const pr = hasMorph(asset) ? paperRatio(asset) : null;
  if (pr?.gm) gmPaper.push(pr.gm);
  if (pr?.gm && pr.bounds < pr.n) gmPaperInterp.push(pr.gm);
  const prDetail = pr?.gm ? `${pr.min.toFixed(2)}-${pr.max.toFixed(2)}, ${pr.n} points (${pr.bounds} ≤ bounds), bpfv ${+pr.lo.toPrecision(4)}-${+pr.hi.toPrecision(4)}` : '';
  const f = raw.ratios.length || raw.uncovered ? [...raw.flags].join('; ') || 'none' : '-';
  const cell = (h) => (h.gm === null ? 'n/a' : `${h.bounds === h.ratios.length ? '≤ ' : ''}${h.gm.toFixed(3)}`);
  out.push(`| ${asset} | ${cell(raw)} | ${cell(gzp)} | ${raw.ratios.length}/${raw.ratios.length + raw.uncovered} | ${raw.bounds} | ${f} | ${paperCell(asset)} | ${prDetail} |`);
  hl.push(`  ${asset.padEnd(22)} raw ${cell(raw).padStart(8)}  gzip ${cell(gzp).padStart(8)}  (${raw.ratios.length}/${raw.ratios.length + raw.uncovered} -vp points, ${raw.bounds} bounds)` +
    `  rmse/paper ${paperCell(asset)}${f !== 'none' && f !== '-' ? '  gltfpack: ' + f : ''}`);
}
const gR = geomean(gmRaw), gG = geomean(gmGz), gP = geomean(gmPaper), gPI = geomean(gmPaperInterp);
out.push(`| **geometric mean** (${gmRaw.length} assets raw, ${gmGz.length} gzip, ${gmPaper.length} paper) | **${gR?.toFixed(3) ?? 'n/a'}** | **${gG?.toFixed(3) ?? 'n/a'}** | | | | **${gP?.toFixed(3) ?? 'n/a'}** | ${gmPaperInterp.length} assets not only ≤ bounds: ${gPI?.toFixed(3) ?? 'n/a'} |`);
out.push('');
out.push(`**Headline: ours / gltfpack -cc -af 0 at equal or lower animated rmse = ${gR?.toFixed(3) ?? 'n/a'} raw, ${gG?.toFixed(3) ?? 'n/a'} gzip -9** ` +
  `(geometric mean over ${gmRaw.length} assets); **our rmse / the paper preset's at equal bpfv = ${gP?.toFixed(3) ?? 'n/a'}** ` +
  `(geometric mean over ${gmPaper.length} morph-target assets; ${gPI?.toFixed(3) ?? 'n/a'} over the ${gmPaperInterp.length} whose figure is not only ≤ bounds).`);
const cacheLine = `vertex caches (asset_kind cache=1: the classic corpus, the generated kinds): ${geomean(cacheRaw)?.toFixed(3) ?? 'n/a'} raw, ` +
  `${geomean(cacheGz)?.toFixed(3) ?? 'n/a'} gzip -9 (geometric mean over ${cacheGz.length} assets; issue 11's target: at most 0.12)`;
const restGz = assets.filter((a) => !isCache(a)).map((a) => headline(a, gz).gm).filter((x) => x !== null);
out.push('');
out.push(`**${cacheLine}**; the other assets: ${geomean(restGz)?.toFixed(3) ?? 'n/a'} gzip -9 (${restGz.length}).`);
console.log(out.join('\n'));
if (readmeTablePath) {
  const t = ['| asset | ours / gltfpack -cc -af 0, raw | gzip -9 | raw, images apart | gzip, images apart | ours / gltfpack -vp 10/12/14, raw | gzip | ours / paper rmse at equal bpfv |',
    '|---|---:|---:|---:|---:|---:|---:|---:|'];
  const cell = (h) => (h.gm === null ? 'n/a' : `${h.bounds === h.ratios.length ? '≤ ' : ''}${h.gm.toFixed(3)}`);
  for (const asset of assets) {
    const w = wholeCells.get(asset) ?? ['n/a', 'n/a', 'n/a', 'n/a'];
    t.push(`| ${asset} | ${w.join(' | ')} | ${cell(headline(asset, bytes))} | ${cell(headline(asset, gz))} | ${paperCell(asset)} |`);
  }
  const g = (xs) => (xs.length ? `**${geomean(xs).toFixed(3)}** (${xs.length})` : 'n/a');
  t.push(`| **geometric mean** (assets) | ${g(wholeRatios.raw)} | ${g(wholeRatios.gz)} | ${g(wholeRatios.rawNoImg)} | ${g(wholeRatios.gzNoImg)} | ` +
    `**${gR?.toFixed(3) ?? 'n/a'}** (${gmRaw.length}) | **${gG?.toFixed(3) ?? 'n/a'}** (${gmGz.length}) | **${gP?.toFixed(3) ?? 'n/a'}** (${gmPaper.length}) |`);
  // Issue 11's two sets: the vertex caches (its 0.12 target) and the other assets (morph targets, skins).
  for (const [label, pick] of [['vertex caches', isCache], ['the other assets', (a) => !isCache(a)]]) {
    const set = assets.filter(pick);
    const of = (f) => set.map(f).filter((x) => x !== null && x !== undefined);
    const whole = (i) => of((a) => wholeRatioOf.get(a)?.[i]);
    t.push(`| *${label}* | ${g(whole(0))} | ${g(whole(1))} | ${g(whole(2))} | ${g(whole(3))} | ` +
      `${g(of((a) => headline(a, bytes).gm))} | ${g(of((a) => headline(a, gz).gm))} | ${g(of((a) => (hasMorph(a) ? paperRatio(a)?.gm : null)))} |`);
  }
  writeFileSync(readmeTablePath, t.join('\n') + '\n');
}
if (headlinePath) writeFileSync(headlinePath, ['headline: ours / gltfpack -cc -af 0 at equal or lower animated rmse (geometric mean over -vp 10/12/14); ours / paper preset rmse at equal bpfv_file',
  ...hl, `  ${wholeLine}`, `  ${cacheLine}`, `  geometric mean over ${gmRaw.length} assets: raw ${gR?.toFixed(3) ?? 'n/a'}, gzip ${gG?.toFixed(3) ?? 'n/a'}; rmse / paper over ${gmPaper.length} assets: ${gP?.toFixed(3) ?? 'n/a'} (${gPI?.toFixed(3) ?? 'n/a'} over the ${gmPaperInterp.length} not only ≤ bounds)`].join('\n') + '\n');
