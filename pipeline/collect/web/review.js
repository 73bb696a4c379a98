// One submission replayed beside its top-down map (the client's replay
// mode, every step checked against the recording), with its validation and
// the researcher's approve / reject.
"use strict";
(() => {
  const hc = window.homeseekClient;
  const $ = (id) => document.getElementById(id);
  const id = decodeURIComponent(location.pathname.split("/").filter(Boolean)[1] ?? "");
  const token = sessionStorage.getItem("homeseek:admin") ?? "";
  const api = (path, body) => hc.apiCall(path, token, body);
  const facts = (row, validation) => {
    const dl = $("review-facts");
    dl.replaceChildren();
    const add = (k, v) => dl.append(Object.assign(document.createElement("dt"), { textContent: k }), Object.assign(document.createElement("dd"), { textContent: v ?? "–" }));
    add("Recording", id);
    add("Participant", row?.participant);
    add("Episode", `${row?.task} ${row?.episode_id}`);
    add("Steps", row?.steps);
    add("Validation", validation);
    add("Collection rule", row?.success == null ? null : row.success ? "held" : "did not hold");
    add("SPL", row?.spl?.toFixed(3));
    add("Review", `${row?.review}${row?.review_reason ? `: ${row.review_reason}` : ""}`);
  };
  async function boot() {
    const r = await api(`api/admin/recordings/${encodeURIComponent(id)}`);
    $("review-panel").hidden = false;
    facts(r.row, r.validation);
    const decide = (body) =>
      api("api/admin/review", { ids: [id], ...body })
        .then(async () => {
          $("review-status").textContent = "Saved.";
          facts((await api(`api/admin/recordings/${encodeURIComponent(id)}`)).row, r.validation);
        })
        .catch((e) => ($("review-status").textContent = e.message));
    $("approve").onclick = () => decide({ decision: "approve" });
    $("reject").onclick = () => decide({ decision: "reject", reason: $("review-reason").value });
    if (!r.scene) throw new Error(`the scene of ${id} is not served here`);
    $("stage").hidden = false;
    await hc.loadScene(r.scene);
    await hc.replayRecording(new TextEncoder().encode(JSON.stringify(r.recording)), { exact: true, tick_ms: r.tick_ms });
    $("title").textContent = `review ${id}`;
    $("loading").hidden = true;
    hc.state.state = "ready";
  }
  $("help-button").onclick = () => ($("help").hidden = !$("help").hidden);
  $("help-close").onclick = () => ($("help").hidden = true);
  boot().catch(hc.fail);
})();
