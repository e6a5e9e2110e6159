// Validates one glTF/GLB file with the Khronos glTF-Validator (npm package gltf-validator, installed
// into build/node by scripts/install-deps.sh; CAGEWARP_NODE_DIR overrides that folder).
// Usage: node tests/validate_gltf.js FILE
// Prints "errors: N warnings: M" and then one line per error; exit 0 when N == 0, 1 when the file has
// errors, 2 when the validator or the file cannot be loaded.
'use strict';
const fs = require('fs');
const path = require('path');

const nodeDir = process.env.CAGEWARP_NODE_DIR || path.join(__dirname, '..', 'build', 'node');
let validator;
try {
  validator = require(path.join(nodeDir, 'node_modules', 'gltf-validator'));
} catch (e) {
  console.log('cannot load gltf-validator from ' + nodeDir + ' (run scripts/install-deps.sh): ' + e.message);
  process.exit(2);
}

const file = process.argv[2];
if (!file) {
  console.log('usage: node validate_gltf.js FILE');
  process.exit(2);
}
let bytes;
try {
  bytes = new Uint8Array(fs.readFileSync(file));
} catch (e) {
  console.log('cannot read ' + file + ': ' + e.message);
  process.exit(2);
}

validator
  .validateBytes(bytes, {
    uri: path.basename(file),
    maxIssues: 100,
    // Everything cagewarp writes is self-contained: any external reference is itself a failure.
    externalResourceFunction: (uri) => Promise.reject(new Error('unexpected external resource ' + uri)),
  })
  .then((report) => {
    const issues = report.issues;
    console.log('errors: ' + issues.numErrors + ' warnings: ' + issues.numWarnings);
    for (const m of issues.messages) {
      if (m.severity === 0) console.log('error ' + m.code + ' at ' + (m.pointer || '-') + ': ' + m.message);
    }
    process.exit(issues.numErrors === 0 ? 0 : 1);
  })
  .catch((e) => {
    console.log('validation failed: ' + e.message);
    process.exit(2);
  });
