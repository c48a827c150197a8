// Runs the Khronos glTF validator (npm gltf-validator 2.0.0-dev.3.10, from the npm cache that
// scripts/setup_npm.sh fills) on one .glb/.gltf file and prints one JSON line on stdout:
//   {"numErrors": N, "numWarnings": N, "numInfos": N, "numHints": N,
//    "messages": [{"code", "severity", "pointer", "message"}, ...]}   (errors and warnings)
// Exit status 0 when the validator ran (whatever it found), 1 when it could not run.
// Nothing is fetched: external resources are not resolved (a GLB has none).
//
// Usage: node tests/ref/validate_gltf.mjs FILE.glb
// Environment: TEACH_NPM_DIR (default ${TEACH_CACHE:-$HOME/.cache/teach}/npm).
import { createRequire } from 'node:module';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';

function fail(msg) {
  process.stderr.write(`validate_gltf: ${msg}\n`);
  process.exit(1);
}

const args = process.argv.slice(2);
if (args.length !== 1) fail('usage: node validate_gltf.mjs FILE.glb');
const file = args[0];

const cache = process.env.TEACH_CACHE || path.join(os.homedir(), '.cache', 'teach');
const npmDir = process.env.TEACH_NPM_DIR || path.join(cache, 'npm');
if (!fs.existsSync(path.join(npmDir, 'node_modules', 'gltf-validator', 'package.json'))) {
  fail(`gltf-validator not found under ${npmDir}/node_modules: run scripts/setup_npm.sh`);
}
const require = createRequire(path.join(npmDir, 'package.json'));
const validator = require('gltf-validator');

let bytes;
try {
  bytes = new Uint8Array(fs.readFileSync(file));
} catch (e) {
  fail(`cannot read ${file}: ${e.message}`);
}

try {
  const report = await validator.validateBytes(bytes, {
    uri: path.basename(file),
    maxIssues: 0,  // no limit
    externalResourceFunction: (uri) => Promise.reject(new Error(`external resource ${uri} not allowed`)),
  });
  const issues = report.issues;
  const messages = issues.messages
    .filter((m) => m.severity <= 1)
    .map((m) => ({ code: m.code, severity: m.severity, pointer: m.pointer ?? null, message: m.message }));
  process.stdout.write(JSON.stringify({
    numErrors: issues.numErrors,
    numWarnings: issues.numWarnings,
    numInfos: issues.numInfos,
    numHints: issues.numHints,
    messages,
  }) + '\n');
} catch (e) {
  fail(`validator failed on ${file}: ${e && e.message ? e.message : e}`);
}
