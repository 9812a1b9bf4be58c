// Validates a glTF 2.0 file with the Khronos glTF Validator (npm gltf-validator, pinned in
// tests/tools/package-lock.json) and prints one JSON line: the issue counts and every error.
// Usage: node tests/tools/validate_gltf.cjs FILE.glb ; exit 0 when it ran (whatever it found).
const fs = require('fs');
const path = require('path');
const validator = require('gltf-validator');

async function main() {
  const file = process.argv[2];
  const bytes = new Uint8Array(fs.readFileSync(file));
  const report = await validator.validateBytes(bytes, {
    uri: path.basename(file),
    maxIssues: 0,
    externalResourceFunction: () => Promise.reject(new Error('no external resources')),
  });
  const errors = report.issues.messages.filter((m) => m.severity === 0);
  console.log(JSON.stringify({
    numErrors: report.issues.numErrors,
    numWarnings: report.issues.numWarnings,
    numInfos: report.issues.numInfos,
    vertices: report.info ? report.info.totalVertexCount : null,
    errors: errors.map((m) => `${m.code} ${m.pointer || ''}: ${m.message}`),
    warnings: report.issues.messages.filter((m) => m.severity === 1)
      .map((m) => `${m.code} ${m.pointer || ''}: ${m.message}`),
  }));
}
main().catch((error) => { console.error(`validate_gltf: ${error.message}`); process.exit(3); });
