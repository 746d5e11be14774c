// Runs the Khronos glTF-Validator (npm `gltf-validator`) on each file named
// on the command line and prints one JSON line per file:
// {"file", "errors", "warnings", "infos", "messages": [...]}.
// Usage: node tests/gltf_validate.js NODE_MODULES_DIR FILE...
const path = require('path');
const fs = require('fs');
const validator = require(path.resolve(process.argv[2], 'gltf-validator'));

async function main() {
  let failed = false;
  for (const file of process.argv.slice(3)) {
    const data = new Uint8Array(fs.readFileSync(file));
    const dir = path.dirname(file);
    try {
      const report = await validator.validateBytes(data, {
        uri: path.basename(file),
        maxIssues: 50,
        externalResourceFunction: (uri) =>
          new Promise((resolve, reject) => {
            fs.readFile(path.join(dir, decodeURIComponent(uri)), (err, d) =>
              err ? reject(err.toString()) : resolve(new Uint8Array(d)));
          }),
      });
      const i = report.issues;
      console.log(JSON.stringify({
        file,
        errors: i.numErrors,
        warnings: i.numWarnings,
        infos: i.numInfos,
        messages: i.messages.map((m) => `${m.severity} ${m.code} ${m.pointer || ''} ${m.message}`),
      }));
    } catch (e) {
      failed = true;
      console.log(JSON.stringify({ file, errors: -1, warnings: -1, infos: -1, messages: [String(e)] }));
    }
  }
  process.exit(failed ? 1 : 0);
}
main();
