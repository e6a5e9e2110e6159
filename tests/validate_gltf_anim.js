// Validates glTF/GLB files with the Khronos glTF-Validator (npm gltf-validator, installed into
// build/node by scripts/install-deps.sh). Usage: node validate_gltf_anim.js VALIDATOR_DIR FILE...
// Prints "errors=<n> warnings=<n> <file>" per file plus each error; exit code 1 when any file has
// errors, 2 when the validator cannot be loaded.
const fs = require('fs');
const path = require('path');

let validator;
try {
  validator = require(path.resolve(process.argv[2], 'node_modules', 'gltf-validator'));
} catch (e) {
  console.log('cannot load gltf-validator from ' + process.argv[2] + ': ' + e.message);
  process.exit(2);
}

async function main() {
  let failed = false;
  for (const file of process.argv.slice(3)) {
    const report = await validator.validateBytes(new Uint8Array(fs.readFileSync(file)), {
      uri: path.basename(file),
      maxIssues: 50,
      externalResourceFunction: (uri) => Promise.reject(new Error('external resource ' + uri)),
    });
    const issues = report.issues;
    console.log('errors=' + issues.numErrors + ' warnings=' + issues.numWarnings + ' ' + file);
    for (const m of issues.messages) {
      if (m.severity === 0) console.log('  error ' + m.code + ' ' + (m.pointer || '') + ': ' + m.message);
    }
    if (issues.numErrors > 0) failed = true;
  }
  process.exit(failed ? 1 : 0);
}
main().catch((e) => {
  console.log('validation failed: ' + e.message);
  process.exit(2);
});
