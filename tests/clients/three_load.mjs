// Loads each .glb named on the command line with three.js's GLTFLoader
// (GLTFLoader.parse, in node) and prints one JSON line per file: whether it
// loaded, its cameras, its lights (type, intensity), its meshes and
// materials, the scene's userData (our `extras.rayshade`), and the
// background and ambient light a three.js app derives from it as
// docs/export.md says.
// Usage: node tests/clients/three_load.mjs NODE_MODULES_DIR FILE...
import fs from 'node:fs';
import path from 'node:path';
import { pathToFileURL } from 'node:url';

const modules = path.resolve(process.argv[2]);
const THREE = await import(pathToFileURL(path.join(modules, 'three/build/three.module.js')));
const { GLTFLoader } = await import(
  pathToFileURL(path.join(modules, 'three/examples/jsm/loaders/GLTFLoader.js')));

// Node has no browser globals and no image decoder: `self` is the global
// object, and createImageBitmap (which GLTFLoader's ImageBitmapLoader
// calls) reads only a PNG's size from its header, so that each texture
// gets its image's true width and height.
globalThis.self = globalThis;
globalThis.createImageBitmap = async (blob) => {
  const b = new Uint8Array(await blob.arrayBuffer());
  const png = [0x89, 0x50, 0x4e, 0x47].every((x, i) => b[i] === x);
  if (!png) throw new Error('not a PNG');
  const v = new DataView(b.buffer, b.byteOffset);
  return { width: v.getUint32(16), height: v.getUint32(20), close() {} };
};
const warn = console.warn;
let textureWarnings = 0;
console.warn = (...a) => {
  if (String(a[0]).includes("Couldn't load texture")) textureWarnings += 1;
  else warn(...a);
};
console.error = console.warn;

function parse(file) {
  const bytes = fs.readFileSync(file);
  const buffer = bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength);
  return new Promise((resolve, reject) => new GLTFLoader().parse(buffer, '', resolve, reject));
}

for (const file of process.argv.slice(3)) {
  try {
    const gltf = await parse(file);
    const lights = [];
    let meshes = 0;
    const materials = new Set();
    const textures = [];
    gltf.scene.traverse((o) => {
      if (o.isLight) lights.push({ type: o.type, intensity: o.intensity, decay: o.decay ?? null });
      if (o.isMesh) {
        meshes += 1;
        materials.add(o.material.type);
        const map = o.material.map;
        if (map && !textures.includes(map)) textures.push(map);
      }
    });
    const rs = gltf.scene.userData.rayshade ?? null;
    // What an app does with the extras (docs/export.md): the background as
    // a linear colour, the environment as an AmbientLight of intensity π.
    const background = rs && new THREE.Color().setRGB(...rs.background, THREE.LinearSRGBColorSpace);
    const ambient = rs && new THREE.AmbientLight(
      new THREE.Color().setRGB(...rs.environment, THREE.LinearSRGBColorSpace), Math.PI);
    console.log(JSON.stringify({
      file,
      ok: true,
      cameras: gltf.cameras.map((c) => ({ type: c.type, fov: c.fov, aspect: c.aspect })),
      lights,
      meshes,
      materials: [...materials],
      images: (gltf.parser.json.images ?? []).length,
      textures: textures.map((t) => [t.image.width, t.image.height]),
      rayshade: rs,
      background: background && background.toArray(),
      ambient: ambient && { color: ambient.color.toArray(), intensity: ambient.intensity },
    }));
  } catch (e) {
    console.log(JSON.stringify({ file, ok: false, error: String(e && e.stack || e) }));
  }
}
if (textureWarnings) warn(`textures that could not be loaded: ${textureWarnings}`);
