// The navmesh build's peer: npm recast-navigation (Recast compiled to WASM)
// timing generateSoloNavMesh on the triangles of a homeseek GLB, with
// Habitat's default agent as homeseek's NavMeshSettings::default() has it.
// Usage: npm install recast-navigation@0.44.0 && node recast_build.mjs FILE.glb
// (BENCHMARKS.md, navigation).
import { readFileSync } from 'node:fs';
import { init } from 'recast-navigation';
import { generateSoloNavMesh } from 'recast-navigation/generators';
const buf = readFileSync(process.argv[2]);
const jsonLen = buf.readUInt32LE(12);
const gltf = JSON.parse(buf.subarray(20, 20 + jsonLen).toString());
const binStart = 20 + jsonLen + 8;
const bin = buf.subarray(binStart);
const acc = (i) => {
  const a = gltf.accessors[i], v = gltf.bufferViews[a.bufferView];
  const off = (v.byteOffset ?? 0) + (a.byteOffset ?? 0);
  const n = a.count * ({ SCALAR: 1, VEC2: 2, VEC3: 3, VEC4: 4 })[a.type];
  if (v.byteStride && v.byteStride !== 4 * ({ SCALAR: 1, VEC2: 2, VEC3: 3 })[a.type]) throw new Error('strided');
  const b = bin.buffer, o = bin.byteOffset + off;
  if (a.componentType === 5126) return new Float32Array(b.slice(o, o + 4 * n));
  if (a.componentType === 5125) return new Uint32Array(b.slice(o, o + 4 * n));
  if (a.componentType === 5123) return new Uint16Array(b.slice(o, o + 2 * n));
  throw new Error('type ' + a.componentType);
};
for (const n of gltf.nodes ?? []) if (n.matrix || n.translation || n.rotation || n.scale) throw new Error('node transform');
// Primitives may share one POSITION accessor: each accessor's vertices once.
const pos = [], idx = [], baseOf = new Map();
for (const m of gltf.meshes) for (const p of m.primitives) {
  const a = p.attributes.POSITION;
  if (!baseOf.has(a)) { baseOf.set(a, pos.length / 3); const P = acc(a); for (let i = 0; i < P.length; i++) pos.push(P[i]); }
  const base = baseOf.get(a);
  const I = acc(p.indices); for (let i = 0; i < I.length; i++) idx.push(base + I[i]);
}
console.log(`${idx.length / 3} triangles, ${pos.length / 3} vertices`);
await init();
const ch = 0.2, cs = 0.05;
const cfg = { cs, ch, walkableSlopeAngle: 45, walkableHeight: Math.ceil(1.5 / ch), walkableClimb: Math.floor(0.2 / ch),
  walkableRadius: Math.ceil(0.1 / cs), maxEdgeLen: Math.round(12 / cs), maxSimplificationError: 1.3,
  minRegionArea: 20, mergeRegionArea: 20, maxVertsPerPoly: 6, detailSampleDist: 6, detailSampleMaxError: 1 };
const P = new Float32Array(pos), I = new Uint32Array(idx);
for (let k = 0; k < 5; k++) {
  const t = process.hrtime.bigint();
  const r = generateSoloNavMesh(P, I, cfg);
  const ms = Number(process.hrtime.bigint() - t) / 1e6;
  if (!r.success) throw new Error(r.error);
  console.log(`build ${k}: ${ms.toFixed(1)} ms`);
  r.navMesh.destroy();
}
