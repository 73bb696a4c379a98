// homeseek's page glue: fetches the scene, the wasm and an episode or a
// recording, forwards keys and ticks to the wasm (homeseek-client's App,
// where every rule lives), draws what it answers, and keeps the
// recording's chunks in IndexedDB until the server acknowledges them.
"use strict";

const $ = (id) => document.getElementById(id);
const params = new URLSearchParams(location.search);
// What the browser tests and benchmarks read.
const state = (window.homeseek = { state: "loading", hud: null, frames: 0, uploaded: 0, pending: 0, error: null, timings: { ticks: [] } });

let wasm = null;

function fail(e) {
  const text = e instanceof Error ? e.message : String(e);
  state.state = "error";
  state.error = text;
  $("error").textContent = text;
  $("error").hidden = false;
  $("loading").hidden = true;
}

async function fetchOk(url, init) {
  let r;
  try {
    r = await fetch(url, init);
  } catch (e) {
    throw new Error(`${url}: ${e.message}`);
  }
  if (!r.ok) {
    let why = await r.text();
    try { why = JSON.parse(why).error ?? why; } catch (_) {}
    throw Object.assign(new Error(`${url}: ${r.status} ${why}`), { status: r.status, reason: why });
  }
  return r;
}
// A JSON API call with a bearer token (the collection server's pages): GET
// without a body, POST with one; the answer parsed.
async function apiCall(path, token, body) {
  const init = { headers: { authorization: `Bearer ${token}` } };
  if (body !== undefined) {
    init.method = "POST";
    init.headers["content-type"] = "application/json";
    init.body = JSON.stringify(body);
  }
  return (await fetchOk(path, init)).json();
}
const bytes = async (url) => new Uint8Array(await (await fetchOk(url)).arrayBuffer());
const json = async (url) => (await fetchOk(url)).json();

// One command to the wasm: slot 0 the command, slots 1-4 its inputs.
function call(command, inputs = {}) {
  const enc = new TextEncoder();
  const put = (slot, data) => {
    const ptr = wasm.hs_input(slot, data.length);
    if (ptr === 0 && data.length > 0) throw new Error(`input ${slot} is too large (${data.length} bytes)`);
    new Uint8Array(wasm.memory.buffer, ptr, data.length).set(data);
  };
  put(0, enc.encode(JSON.stringify(command)));
  for (const [slot, data] of Object.entries(inputs)) put(Number(slot), data);
  const len = wasm.hs_call();
  const out = new TextDecoder().decode(new Uint8Array(wasm.memory.buffer, wasm.hs_output(), len));
  const answer = JSON.parse(out);
  if (!answer.ok) throw new Error(answer.error);
  return answer;
}

async function loadWasm() {
  const module = await WebAssembly.compile(await bytes("homeseek_client.wasm"));
  // The physics crate's solver times itself through wasm-bindgen's
  // imports; the times never change an answer, so they are stubbed. Any
  // other import would be a dependency on the page: refuse it.
  const imports = {};
  for (const imp of WebAssembly.Module.imports(module)) {
    if (!imp.module.startsWith("__wbindgen")) throw new Error(`the wasm imports ${imp.module}.${imp.name}`);
    (imports[imp.module] ??= {})[imp.name] = () => 0;
  }
  wasm = (await WebAssembly.instantiate(module, imports)).exports;
}

function drawFrame() {
  const ptr = wasm.hs_frame();
  if (!ptr) return;
  const px = new Uint8ClampedArray(wasm.memory.buffer, ptr, 640 * 480 * 4).slice();
  $("frame").getContext("2d").putImageData(new ImageData(px, 640, 480), 0, 0);
  state.frames += 1;
}

function drawMap(size) {
  const ptr = wasm.hs_map();
  if (!ptr || !size) return;
  const [w, h] = size;
  const canvas = $("map");
  canvas.width = w;
  canvas.height = h;
  const px = new Uint8ClampedArray(wasm.memory.buffer, ptr, w * h * 4).slice();
  canvas.getContext("2d").putImageData(new ImageData(px, w, h), 0, 0);
}

function showHud(hud) {
  state.hud = hud;
  $("instruction").textContent = hud.instruction;
  $("steps").textContent = hud.steps;
  $("steps-left").textContent = Math.max(0, hud.max_steps - hud.steps);
  const pp = hud.task === "pickplace";
  $("inventory").hidden = !pp;
  $("crosshair").hidden = !pp;
  $("crosshair").classList.toggle("on", !!(hud.target && hud.target.in_reach));
  $("target-label").hidden = $("target").hidden = !pp;
  $("target").textContent = hud.target ? `${hud.target.name}${hud.target.in_reach ? "" : " (too far)"}` : "–";
  $("slot").textContent = hud.held ?? "nothing";
  $("slot").classList.toggle("empty", !hud.held);
  $("message").textContent = hud.message ?? (hud.collided ? "Bump." : "");
  $("submit").disabled = hud.done || state.mode !== "play";
  if (hud.done && hud.result) {
    const ok = hud.result.success > 0;
    $("banner").hidden = false;
    $("banner").textContent = `${ok ? "Success" : "Not a success"} after ${hud.result.steps} steps (SPL ${hud.result.spl.toFixed(2)}).`;
  }
}

// ---- the recording's chunks: kept until acknowledged ---------------------
// In IndexedDB (a long Pick-and-Place recording outgrows localStorage's
// 5 MB), one entry per episode being played.
const kv = (() => {
  let db = null;
  const open = () =>
    new Promise((resolve, reject) => {
      const r = indexedDB.open("homeseek", 1);
      r.onupgradeneeded = () => r.result.createObjectStore("recordings");
      r.onsuccess = () => resolve(r.result);
      r.onerror = () => reject(r.error);
    });
  const run = async (mode, f) => {
    db ??= await open();
    return new Promise((resolve, reject) => {
      const t = db.transaction("recordings", mode);
      const req = f(t.objectStore("recordings"));
      t.oncomplete = () => resolve(req.result);
      t.onerror = () => reject(t.error);
    });
  };
  return {
    get: (k) => run("readonly", (s) => s.get(k)),
    set: (k, v) => run("readwrite", (s) => s.put(v, k)),
    del: (k) => run("readwrite", (s) => s.delete(k)),
  };
})();

let store = null; // { key, recording_id, chunks: [chunk...], acked: [seq...] }
// Where chunks go: a function that sends one and answers the server's
// reply (throwing on failure, with the HTTP status as `status`), or null
// for an episode that is not kept (a study's training episode).
let sink = null;
let onSaved = null;
const postChunk = async (chunk) =>
  (await fetchOk("api/chunks", { method: "POST", headers: { "content-type": "application/json" }, body: JSON.stringify(chunk) })).json();

function saveStore() {
  kv.set(store.key, store).catch((e) => { $("upload").textContent = `Cannot keep the recording in this browser: ${e.message}`; });
}

function collectChunks() {
  let taken = false;
  for (;;) {
    const { chunk } = call({ op: "take_chunk" });
    if (!chunk) break;
    if (sink) store.chunks.push(chunk);
    taken = true;
  }
  if (!sink) return;
  if (taken) saveStore();
  upload();
}

let uploading = false;
async function upload() {
  if (uploading) return;
  uploading = true;
  try {
    for (const chunk of store.chunks) {
      if (store.acked.includes(chunk.seq)) continue;
      const answer = await sink(chunk);
      if (answer.rejected) {
        // The server replayed the finished recording and it did not
        // reproduce: say so; the chunks stay here for a look.
        state.rejected = answer.rejected;
        $("upload").textContent = `The server could not verify this recording: ${answer.rejected}`;
        return;
      }
      store.acked.push(chunk.seq);
      state.uploaded = store.acked.length;
      saveStore();
    }
    const done = store.chunks.some((c) => c.last) && store.acked.length === store.chunks.length;
    state.pending = store.chunks.length - store.acked.length;
    $("upload").textContent = done ? "Recording saved." : store.chunks.length ? `${store.acked.length} of ${store.chunks.length} parts saved` : "";
    if (done) {
      await kv.del(store.key);
      state.saved = store.recording_id;
      if (onSaved) onSaved(store.recording_id);
    }
  } catch (e) {
    state.pending = store.chunks.length - store.acked.length;
    if (e.status >= 400 && e.status < 500 && e.status !== 408 && e.status !== 429) {
      // Refused for good (not ours, malformed, in conflict): retrying
      // cannot help; the chunks stay in this browser.
      state.rejected = e.reason ?? e.message;
      $("upload").textContent = `The server refused this recording: ${state.rejected}`;
    } else {
      $("upload").textContent = `Not saved yet (${e.message}); retrying.`;
      setTimeout(upload, 2000);
    }
  } finally {
    uploading = false;
  }
}

// ---- play mode --------------------------------------------------------------
let tickMs = 143;
let timer = null;
let lastAction = 0;

function tick() {
  timer = null;
  const t0 = performance.now();
  let answer;
  try {
    answer = call({ op: "tick", now: Date.now() });
  } catch (e) {
    return fail(e);
  }
  if (answer.action) {
    // The wasm's share: the step, its 640×480 frame and the HUD.
    (state.timings.wasm ??= []).push(performance.now() - t0);
    if (answer.action !== "NO_OP") state.actions = (state.actions ?? 0) + 1;
    drawFrame();
    showHud(answer.hud);
    lastAction = performance.now();
    state.timings.ticks.push(lastAction - t0);
    if (state.keyDownAt !== undefined) {
      (state.timings.keyToFrame ??= []).push(lastAction - state.keyDownAt);
      state.keyDownAt = undefined;
    }
    collectChunks();
  }
  if (!state.hud.done) timer = setTimeout(tick, tickMs);
  else if (onDone) {
    const f = onDone;
    onDone = null;
    f(state.hud);
  }
}

const GAME_KEYS = new Set(["KeyW", "KeyS", "KeyA", "KeyD", "ArrowLeft", "ArrowRight", "ArrowUp", "ArrowDown", "Space"]);

function onKey(e, down) {
  if (e.code === "KeyH" && down) return toggleHelp();
  if (!GAME_KEYS.has(e.code) || !$("help").hidden || !$("confirm").hidden) return;
  e.preventDefault();
  if (e.repeat) return;
  const { used } = call({ op: "key", code: e.code, down });
  // A press after a quiet spell acts at once instead of at the next tick.
  if (used && down && timer !== null && performance.now() - lastAction >= tickMs) {
    state.keyDownAt = e.timeStamp;
    clearTimeout(timer);
    tick();
  }
}

function toggleHelp() {
  $("help").hidden = !$("help").hidden;
}

let onDone = null;

async function play(manifest, task, index) {
  const entry = manifest.episodes[task]?.[index];
  if (!entry) throw new Error(`no ${task} episode ${index} on this server`);
  const episode = await json(`api/episodes/${task}/${index}`);
  await playEpisode({ episode, task, key: `homeseek:${manifest.scene.name}:${task}:${entry.id}`, upload: postChunk });
}

// Plays one episode: `episode` the EpisodeSpec JSON; `key` where its
// chunks are kept in this browser; `upload(chunk)` sends one (null: not
// kept); `recordingId` the id to record under (else a fresh one);
// `serverChunks` what the server already holds, to resume from when this
// browser kept nothing; `done(hud)` when the episode ends, `saved(id)` when
// its last chunk is acknowledged.
async function playEpisode({ episode: spec, task, key, upload: send, recordingId, serverChunks, done, saved }) {
  state.mode = "play";
  sink = send ?? null;
  onDone = done ?? null;
  onSaved = saved ?? null;
  const episode = new TextEncoder().encode(JSON.stringify(spec));
  let kept = null;
  try {
    kept = await kv.get(key);
  } catch (e) {
    console.warn("cannot read the kept recordings; starting afresh:", e);
  }
  let answer;
  let resumedNote = "";
  if (recordingId && kept && kept.recording_id !== recordingId) kept = null;
  if (!(kept && Array.isArray(kept.chunks) && kept.chunks.length) && Array.isArray(serverChunks) && serverChunks.length) {
    // Another browser (or a cleared one) began it: take up what the server holds.
    kept = { key, recording_id: recordingId ?? serverChunks[0].header.recording_id, chunks: serverChunks, acked: serverChunks.map((c) => c.seq) };
  }
  if (kept && Array.isArray(kept.chunks) && Array.isArray(kept.acked) && kept.chunks.length && !kept.chunks.some((c) => c.last)) {
    try {
      answer = call({ op: "start", recording_id: kept.recording_id, now: Date.now(), chunks: kept.chunks }, { 4: episode });
      store = kept;
      resumedNote = `Resumed where you left off (${answer.resumed_steps} steps).`;
    } catch (e) {
      console.warn("the kept recording does not resume; starting afresh:", e);
      resumedNote = `Could not resume the kept recording (${e.message}); starting again.`;
    }
  }
  if (!answer) {
    const id = recordingId ?? (crypto.randomUUID ? crypto.randomUUID() : `${Date.now()}-${Math.random()}`.replace(/[^0-9a-z-]/gi, ""));
    answer = call({ op: "start", recording_id: id, now: Date.now() }, { 4: episode });
    store = { key, recording_id: id, chunks: [], acked: [] };
  }
  state.recording_id = store.recording_id;
  tickMs = answer.tick_ms;
  document.body.classList.toggle("pickplace", task === "pickplace");
  drawFrame();
  showHud(answer.hud);
  if (resumedNote) $("message").textContent = resumedNote;
  collectChunks();
  addEventListener("keydown", (e) => onKey(e, true));
  addEventListener("keyup", (e) => onKey(e, false));
  addEventListener("blur", () => call({ op: "blur" }));
  $("submit").onclick = () => { $("confirm").hidden = false; $("confirm-yes").focus(); };
  $("confirm-no").onclick = () => { $("confirm").hidden = true; };
  $("confirm-yes").onclick = () => {
    $("confirm").hidden = true;
    try {
      showHud(call({ op: "submit", now: Date.now() }).hud);
      collectChunks();
    } catch (e) { fail(e); }
  };
  if (!localStorage.getItem("homeseek:help-seen")) {
    $("help").hidden = false;
    localStorage.setItem("homeseek:help-seen", "1");
  }
  timer = setTimeout(tick, tickMs);
}

// ---- replay mode ------------------------------------------------------------
async function replay(manifest, index) {
  const entry = manifest.replays[index];
  if (!entry) throw new Error(`no replay ${index} on this server`);
  await replayRecording(await bytes(`api/replays/${index}`), entry);
}

// Replays a recording (its JSON bytes) beside the map: `exact` checks every
// step against the recording, `tick_ms` paces Play.
async function replayRecording(recording, entry = {}) {
  state.mode = "replay";
  let view = call({ op: "playback", exact: entry.exact !== false }, { 4: recording });
  $("replay-controls").hidden = false;
  $("submit").hidden = true;
  const show = (v) => {
    view = v;
    drawFrame();
    drawMap(v.map_size);
    showHud(v.hud);
    $("scrub").max = v.steps - 1;
    $("scrub").value = v.step;
    $("replay-step").textContent = `step ${v.step} / ${v.steps - 1}`;
    $("replay-action").textContent = v.action ?? "";
    state.replayStep = v.step;
  };
  show(view);
  let playing = null;
  const stop = () => { clearInterval(playing); playing = null; $("play").textContent = "Play"; };
  const advance = () => {
    try {
      const v = call({ op: "advance" });
      show(v);
      if (!v.more || v.step >= v.steps - 1) stop();
    } catch (e) { stop(); fail(e); }
  };
  $("play").onclick = () => {
    if (playing) return stop();
    $("play").textContent = "Pause";
    playing = setInterval(advance, entry.tick_ms ?? 100);
  };
  $("step").onclick = () => { stop(); advance(); };
  $("restart").onclick = () => { stop(); try { show(call({ op: "seek", step: 0 })); } catch (e) { fail(e); } };
  $("scrub").oninput = () => { stop(); try { show(call({ op: "seek", step: Number($("scrub").value) })); } catch (e) { fail(e); } };
  addEventListener("keydown", (e) => {
    if (e.code === "KeyP") $("play").click();
    if (e.code === "Period") $("step").click();
  });
}

// ---- the menu ---------------------------------------------------------------
function menu(manifest) {
  $("menu").hidden = false;
  $("menu-scene").textContent = manifest.scene.name;
  const list = (el, items, href) => {
    for (const [i, it] of items.entries()) {
      const li = document.createElement("li");
      const a = document.createElement("a");
      a.href = href(i);
      a.textContent = it.label;
      li.append(a);
      el.append(li);
    }
    if (!items.length) el.append(Object.assign(document.createElement("li"), { textContent: "none" }));
  };
  list($("menu-objectnav"), manifest.episodes.objectnav, (i) => `?task=objectnav&episode=${i}`);
  list($("menu-pickplace"), manifest.episodes.pickplace, (i) => `?task=pickplace&episode=${i}`);
  list($("menu-replays"), manifest.replays, (i) => `?replay=${i}`);
  state.state = "menu";
}

async function boot() {
  const t0 = performance.now();
  $("help-button").onclick = toggleHelp;
  $("help-close").onclick = toggleHelp;
  const manifest = await json("api/manifest");
  $("title").textContent = manifest.scene.name;
  if (!params.has("episode") && !params.has("replay")) return menu(manifest);
  $("stage").hidden = false;
  await loadScene(manifest.scene);
  if (params.has("replay")) {
    await replay(manifest, Number(params.get("replay")));
    $("title").textContent = `${manifest.scene.name} · replay ${manifest.replays[Number(params.get("replay"))].label}`;
  } else {
    const task = params.get("task") ?? "objectnav";
    await play(manifest, task, Number(params.get("episode")));
    $("title").textContent = `${manifest.scene.name} · ${task === "pickplace" ? "Pick-and-Place" : "ObjectNav"} episode ${manifest.episodes[task][Number(params.get("episode"))].id}`;
  }
  $("loading").hidden = true;
  state.timings.firstFrame = performance.now() - t0;
  state.timings.sinceNavigation = performance.now();
  state.state = "ready";
}

// Fetches the wasm (once) and a scene's files (`{name, glb, semantic,
// navmesh}`: their addresses), and loads the scene.
async function loadScene(scene) {
  const [, glb, semantic, navmesh] = await Promise.all([
    wasm ? null : loadWasm(),
    bytes(scene.glb),
    bytes(scene.semantic),
    bytes(scene.navmesh),
  ]);
  call({ op: "load", name: scene.name }, { 1: glb, 2: semantic, 3: navmesh });
}

// What the collection server's pages (study.js, review.js) build on.
window.homeseekClient = { state, call, fail, fetchOk, apiCall, json, bytes, loadScene, playEpisode, replayRecording, drawFrame, showHud };

if (document.body.dataset.page === "view") boot().catch(fail);
