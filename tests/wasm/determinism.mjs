// Runs the wasm32 build of homeseek-tests and checks that procedural homes,
// the scripted physics sequence and ObjectNav episodes (navmesh, geodesics,
// demonstrators, measures, rendered sensors) give the same fingerprints as
// the native build (tests/wasm/golden.json).
// Usage: node tests/wasm/determinism.mjs path/to/homeseek_tests.wasm
import { readFileSync } from "node:fs";

const [wasmPath] = process.argv.slice(2);
const golden = JSON.parse(readFileSync(new URL("./golden.json", import.meta.url)));
const module = new WebAssembly.Module(readFileSync(wasmPath));
// Clarabel (the physics crate's placement solver) times its iterations with
// `web-time`, which imports `performance.now` through wasm-bindgen. The
// timings never change an answer (no time limit is set), so the probe runs
// the raw module with those imports stubbed to 0. Any other import is a
// dependency on the host that the simulation must not have: fail.
const imports = {};
for (const imp of WebAssembly.Module.imports(module)) {
  if (!imp.module.startsWith("__wbindgen")) {
    console.log(`FAIL unexpected host import ${imp.module}.${imp.name}`);
    process.exit(1);
  }
  imports[imp.module] ??= {};
  imports[imp.module][imp.name] = () => 0;
}
const instance = new WebAssembly.Instance(module, imports);
let failed = 0;
let total = 0;
function check(label, got, want) {
  total += 1;
  const ok = got === want;
  if (!ok) failed += 1;
  console.log(`${ok ? "ok  " : "FAIL"} ${label}: wasm32 ${got}, native ${want}`);
}
const home = instance.exports.homeseek_home_fingerprint;
for (const [seed, rooms, want] of golden.homes) {
  check(`home seed ${seed} rooms ${rooms}`, BigInt.asUintN(64, home(BigInt(seed), rooms)).toString(), want);
}
const physics = instance.exports.homeseek_physics_fingerprint;
for (const [seed, ticks, want] of golden.physics) {
  check(`physics seed ${seed} ticks ${ticks}`, BigInt.asUintN(64, physics(BigInt(seed), ticks)).toString(), want);
}
const objectnav = instance.exports.homeseek_objectnav_fingerprint;
for (const [seed, episodes, want] of golden.objectnav) {
  check(`objectnav seed ${seed} episodes ${episodes}`, BigInt.asUintN(64, objectnav(BigInt(seed), episodes)).toString(), want);
}
console.log(`wasm determinism: ${total - failed} passed, ${failed} failed`);
process.exit(failed ? 1 : 0);
