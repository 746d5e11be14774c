// Runs what `gltf-transform dedup` and then `gltf-transform prune` do, with
// the CLI's defaults, on each file named on the command line, in one node
// process (the CLI would start node twice per file), and prints one JSON
// line per file: {"file", "bytes", "after"} (bytes of the file, and of
// the output of dedup + prune).
// Usage: node tests/gltf_transform.js NODE_MODULES_DIR FILE...
const path = require('path');
const fs = require('fs');
const modules = process.argv[2];
const { Logger, NodeIO, PropertyType } = require(path.resolve(modules, '@gltf-transform/core'));
const { ALL_EXTENSIONS } = require(path.resolve(modules, '@gltf-transform/extensions'));
const { dedup, prune } = require(path.resolve(modules, '@gltf-transform/functions'));

async function main() {
  const io = new NodeIO().registerExtensions(ALL_EXTENSIONS);
  let failed = false;
  for (const file of process.argv.slice(3)) {
    try {
      const doc = await io.read(file);
      doc.setLogger(new Logger(Logger.Verbosity.SILENT));
      // `gltf-transform dedup`: every property type its options default to.
      await doc.transform(dedup({
        propertyTypes: [PropertyType.ACCESSOR, PropertyType.MATERIAL, PropertyType.MESH,
          PropertyType.SKIN, PropertyType.TEXTURE],
      }));
      // `gltf-transform prune`: the CLI's defaults.
      await doc.transform(prune({
        keepAttributes: false, keepIndices: false, keepLeaves: false, keepSolidTextures: false,
      }));
      const out = await io.writeBinary(doc);
      console.log(JSON.stringify({ file, bytes: fs.statSync(file).size, after: out.byteLength }));
    } catch (e) {
      failed = true;
      console.log(JSON.stringify({ file, bytes: -1, after: -1, error: String(e) }));
    }
  }
  process.exit(failed ? 1 : 0);
}
main();
