// Prints a SHA-256 of an asset's content: the .glb/.gltf file plus every external buffer and image it references
// (relative URIs), so run_competitors.sh lists an asset found twice (corpus, gltf_samples/, extra paths) once.
// usage: node asset_id.mjs FILE
import { createHash } from 'node:crypto';
import { readFileSync } from 'node:fs';
import { dirname, join } from 'node:path';

const path = process.argv[2];
const bytes = readFileSync(path);
const isGlb = bytes.readUInt32LE(0) === 0x46546c67;
const json = JSON.parse(isGlb ? bytes.subarray(20, 20 + bytes.readUInt32LE(12)).toString('utf8') : bytes.toString('utf8'));
const hash = createHash('sha256').update(bytes);
const external = [...(json.buffers ?? []), ...(json.images ?? [])]
  .map((item) => item.uri)
  .filter((uri) => uri && !uri.startsWith('data:') && !uri.includes('://'));
for (const uri of [...new Set(external)].sort()) hash.update(uri).update(readFileSync(join(dirname(path), decodeURIComponent(uri))));
console.log(hash.digest('hex'));
