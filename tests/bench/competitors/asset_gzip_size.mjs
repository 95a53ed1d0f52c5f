// Prints the zlib level-9 gzip size of an asset: the .glb/.gltf file plus every external buffer and image
// it references (relative URIs), each compressed on its own, as a web server would send them.
// usage: node asset_gzip_size.mjs FILE
import { readFileSync } from 'node:fs';
import { dirname, join } from 'node:path';
import { gzipSync } from 'node:zlib';

const path = process.argv[2];
const bytes = readFileSync(path);
const isGlb = bytes.readUInt32LE(0) === 0x46546c67;
const json = JSON.parse(isGlb ? bytes.subarray(20, 20 + bytes.readUInt32LE(12)).toString('utf8') : bytes.toString('utf8'));
const external = [...(json.buffers ?? []), ...(json.images ?? [])]
  .map((item) => item.uri)
  .filter((uri) => uri && !uri.startsWith('data:') && !uri.includes('://'));
let total = gzipSync(bytes, { level: 9 }).length;
for (const uri of new Set(external)) total += gzipSync(readFileSync(join(dirname(path), decodeURIComponent(uri))), { level: 9 }).length;
console.log(total);
