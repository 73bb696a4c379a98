// A study's participant flow, over the collection server's API: arrive
// from the platform's link, consent, instructions, a practice episode (not
// kept), the study's episodes (uploaded as they are played, resumed after a
// reload or in a new tab), the feedback form, the way back to the platform.
// The server says at every step where the visit is; this page only shows it.
"use strict";
(() => {
  const hc = window.homeseekClient;
  const $ = (id) => document.getElementById(id);
  const study = decodeURIComponent(location.pathname.split("/").filter(Boolean)[1] ?? "");
  const query = Object.fromEntries(new URLSearchParams(location.search));
  const tokenKey = `homeseek:token:${study}:${location.search}`;
  let token = sessionStorage.getItem(tokenKey);
  // What the browser tests read.
  const flowState = (window.homeseekFlow = { stage: "loading" });

  const api = (path, body) => hc.apiCall(path, token, body);

  const show = (id) => {
    for (const s of document.querySelectorAll("#flow > div")) s.hidden = s.id !== id;
    $("flow").hidden = !id;
  };
  const paragraphs = (el, text) =>
    el.replaceChildren(...text.split(/\n\s*\n/).map((t) => Object.assign(document.createElement("p"), { textContent: t })));
  const go = (promise) => promise.then(render).catch(hc.fail);

  async function render(flow) {
    flowState.flow = flow;
    flowState.stage = flow.stage;
    $("loading").hidden = true;
    $("title").textContent = `study ${study}`;
    switch (flow.stage) {
      case "consent":
        show("flow-consent");
        paragraphs($("consent-text"), flow.consent);
        $("consent-yes").onclick = () => go(api("api/consent", { agree: true }));
        $("consent-no").onclick = () => go(api("api/consent", { agree: false }));
        break;
      case "instructions":
        show("flow-instructions");
        paragraphs($("instructions-text"), flow.instructions);
        $("instructions-ok").onclick = () => go(api("api/instructions", {}));
        break;
      case "training":
      case "task":
        await episode(flow);
        break;
      case "feedback":
        show("flow-feedback");
        $("feedback-form").onsubmit = (e) => {
          e.preventDefault();
          const f = $("feedback-form").elements;
          go(api("api/feedback", { difficulty: Number(f.difficulty.value), controls_ok: f.controls.value === "yes", comments: f.comments.value }));
        };
        break;
      case "done":
        show("flow-done");
        finish(flow.completion);
        break;
      default:
        show("flow-message");
        $("message-text").textContent = flow.message ?? flow.stage;
    }
  }

  function finish(c) {
    $("completion-code").textContent = c.code;
    if (c.kind === "mturk_form") {
      $("done-text").textContent = "Submit the HIT to be paid.";
      const form = $("mturk-form");
      form.action = c.action;
      form.elements.assignmentId.value = c.assignment_id;
      form.elements.code.value = c.code;
      form.hidden = false;
    } else if (c.kind === "redirect") {
      $("done-text").textContent = "Go back to Prolific to be paid (or paste the code there).";
      $("prolific-href").href = c.url;
      $("prolific-link").hidden = false;
    } else {
      $("done-text").textContent = "Keep this code: it shows you took part.";
    }
  }

  // One episode per page load: when it ends (saved, or the practice
  // submitted), the page reloads and the server says what comes next.
  async function episode(flow) {
    show(null);
    const e = flow.episode;
    const practice = e.kind === "training";
    $("stage").hidden = false;
    await hc.loadScene(e.scene);
    $("title").textContent = practice
      ? "Practice episode (not kept)"
      : `Episode ${flow.done + 1} of ${flow.per_session}`;
    const next = (text) => {
      $("stage").hidden = true;
      show("flow-between");
      $("between-text").textContent = text;
      setTimeout(() => location.reload(), 1200);
    };
    await hc.playEpisode({
      episode: e.spec,
      task: flow.task,
      key: `homeseek:study:${study}:${e.recording_id ?? "practice"}`,
      recordingId: e.recording_id ?? undefined,
      serverChunks: e.chunks,
      upload: practice ? null : (chunk) => api("api/chunks", chunk),
      done: practice
        ? () => api("api/training", {}).then(() => next("Practice done. Now the study's episodes.")).catch(hc.fail)
        : null,
      saved: practice ? null : () => next("Saved. Thank you!"),
    });
    $("loading").hidden = true;
    hc.state.state = "ready";
  }

  async function boot() {
    if (token) {
      try {
        return await render(await api("api/flow"));
      } catch (e) {
        if (e.status !== 401) throw e;
        token = null; // expired, or from another server: arrive again
      }
    }
    const r = await hc.fetchOk("api/arrive", {
      method: "POST",
      headers: { "content-type": "application/json" },
      body: JSON.stringify({ study, query }),
    });
    const a = await r.json();
    if (a.preview) {
      $("loading").hidden = true;
      show("flow-preview");
      paragraphs($("preview-text"), a.instructions);
      flowState.stage = "preview";
      return;
    }
    token = a.token;
    sessionStorage.setItem(tokenKey, token);
    await render(a);
  }

  $("help-button").onclick = () => ($("help").hidden = !$("help").hidden);
  $("help-close").onclick = () => ($("help").hidden = true);
  boot().catch(hc.fail);
})();
