// Validates glTF/GLB files with the Khronos glTF-Validator.
// Usage: node validate.mjs <file>...   (run ./install.sh once first)
// Prints one summary line per file and every error and warning; exits 1 if any file has errors
// or warnings. Infos and hints (e.g. UNSUPPORTED_EXTENSION for EXT_tdct_compression and
// KHR_draco_mesh_compression, which the validator does not decode) are counted, not failed.
import { readFile } from 'node:fs/promises';
import path from 'node:path';
import validator from 'gltf-validator';

const SEVERITY = ['error', 'warning', 'info', 'hint'];

async function validateFile(file) {
  const bytes = new Uint8Array(await readFile(file));
  const directory = path.dirname(file);
  const report = await validator.validateBytes(bytes, {
    uri: path.basename(file),
    maxIssues: 0, // report everything
    // External buffers and images resolve relative to the validated file.
    externalResourceFunction: async (uri) =>
      new Uint8Array(await readFile(path.resolve(directory, decodeURIComponent(uri)))),
  });
  const { numErrors, numWarnings, numInfos, numHints, messages } = report.issues;
  console.log(`${numErrors || numWarnings ? 'FAIL' : 'ok  '} ${file}: ${numErrors} errors, ` +
              `${numWarnings} warnings, ${numInfos} infos, ${numHints} hints`);
  for (const m of messages) {
    if (m.severity <= 1) console.log(`  ${SEVERITY[m.severity]} ${m.code} ${m.pointer ?? ''}: ${m.message}`);
  }
  return numErrors + numWarnings;
}

const files = process.argv.slice(2);
if (files.length === 0) {
  console.error('usage: node validate.mjs <file.glb|file.gltf>...');
  process.exit(2);
}
let failed = false;
for (const file of files) {
  try {
    if (await validateFile(file)) failed = true;
  } catch (error) {
    console.log(`FAIL ${file}: ${error.message ?? error}`);
    failed = true;
  }
}
process.exit(failed ? 1 : 0);
