// Validates glTF/GLB files with the Khronos glTF-Validator (npm package gltf-validator, installed
// into build/node by .ci/install-deps.sh; CAGEWARP_NODE_DIR overrides that folder).
// Usage: node tests/validate_gltf.js FILE...
// Prints "errors: N warnings: M FILE" and then one line per error for each file; exit 0 when no file
// has errors, 1 when one has, 2 when the validator or a file cannot be loaded.
'use strict';
const fs = require('fs');
const path = require('path');

const nodeDir = process.env.CAGEWARP_NODE_DIR || path.join(__dirname, '..', 'build', 'node');
let validator;
try {
  validator = require(path.join(nodeDir, 'node_modules', 'gltf-validator'));
} catch (e) {
  console.log('cannot load gltf-validator from ' + nodeDir + ' (run .ci/install-deps.sh): ' + e.message);
  process.exit(2);
}

const files = process.argv.slice(2);
if (files.length === 0) {
  console.log('usage: node validate_gltf.js FILE...');
  process.exit(2);
}

// One line "errors: N warnings: M FILE" per file, then its errors; exit 1 when any file has errors.
async function validateOne(file) {
  const bytes = new Uint8Array(fs.readFileSync(file));
  const report = await validator.validateBytes(bytes, {
    uri: path.basename(file),
    maxIssues: 100,
    // Everything cagewarp writes is self-contained: any external reference is itself a failure.
    externalResourceFunction: (uri) => Promise.reject(new Error('unexpected external resource ' + uri)),
  });
  const issues = report.issues;
  console.log('errors: ' + issues.numErrors + ' warnings: ' + issues.numWarnings + ' ' + file);
  for (const m of issues.messages) {
    if (m.severity === 0) console.log('error ' + m.code + ' at ' + (m.pointer || '-') + ': ' + m.message);
  }
  return issues.numErrors === 0;
}

(async () => {
  let ok = true;
  for (const file of files) ok = (await validateOne(file)) && ok;
  process.exit(ok ? 0 : 1);
})().catch((e) => {
  console.log('validation failed: ' + e.message);
  process.exit(2);
});
