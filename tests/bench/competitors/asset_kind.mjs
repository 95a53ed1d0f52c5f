// Prints what an asset holds, for run_competitors.sh to pick our flags and sweeps: one line
// "morph=0|1 other=0|1 skin=0|1 animations=N" (morph: some primitive has morph targets; other: some primitive has
// none, i.e. static or skinned geometry that only `--draco-static` compresses; skin: some node has a skin; cache: a
// vertex cache, i.e. some primitive has at least 16 morph targets shown by a STEP weights animation, one frame per
// target, as the classic corpus files and `tdct-animgen --out FILE.glb` write them).
// usage: node asset_kind.mjs FILE
import { readFileSync } from 'node:fs';

const bytes = readFileSync(process.argv[2]);
const isGlb = bytes.readUInt32LE(0) === 0x46546c67;
const json = JSON.parse(isGlb ? bytes.subarray(20, 20 + bytes.readUInt32LE(12)).toString('utf8') : bytes.toString('utf8'));
const prims = (json.meshes ?? []).flatMap((m) => m.primitives ?? []);
const morph = prims.some((p) => (p.targets ?? []).length > 0);
const other = prims.some((p) => !(p.targets ?? []).length);
const skin = (json.nodes ?? []).some((n) => n.skin !== undefined);
const stepWeights = (json.animations ?? []).some((a) =>
  (a.channels ?? []).some((c) => c.target?.path === 'weights' && (a.samplers ?? [])[c.sampler]?.interpolation === 'STEP'));
const cache = stepWeights && prims.some((p) => (p.targets ?? []).length >= 16);
console.log(`morph=${+morph} other=${+other} skin=${+skin} cache=${+cache} animations=${(json.animations ?? []).length}`);
