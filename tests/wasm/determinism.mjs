// Runs the wasm32 build of homeseek-tests and checks that procedural homes
// have the same fingerprints as the native build (tests/wasm/golden.json).
// Usage: node tests/wasm/determinism.mjs path/to/homeseek_tests.wasm
import { readFileSync } from "node:fs";

const [wasmPath] = process.argv.slice(2);
const golden = JSON.parse(readFileSync(new URL("./golden.json", import.meta.url)));
const { instance } = await WebAssembly.instantiate(readFileSync(wasmPath), {});
const fingerprint = instance.exports.homeseek_home_fingerprint;
let failed = 0;
for (const [seed, rooms, want] of golden.homes) {
  const got = BigInt.asUintN(64, fingerprint(BigInt(seed), rooms)).toString();
  const ok = got === want;
  if (!ok) failed += 1;
  console.log(`${ok ? "ok  " : "FAIL"} seed ${seed} rooms ${rooms}: wasm32 ${got}, native ${want}`);
}
console.log(`wasm determinism: ${golden.homes.length - failed} passed, ${failed} failed`);
process.exit(failed ? 1 : 0);
