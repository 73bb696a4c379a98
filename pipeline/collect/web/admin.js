// The researcher's list: a study's dashboard, its submissions with
// filters, approve / reject (selected, or every valid one), participants'
// statistics and blocking. Each submission opens in the replay page.
"use strict";
(() => {
  const $ = (id) => document.getElementById(id);
  const state = (window.homeseekAdmin = { ready: false });
  let token = sessionStorage.getItem("homeseek:admin") ?? "";
  const api = (path, body) => window.homeseekClient.apiCall(path, token, body);
  const fail = (e) => {
    $("error").textContent = e.message;
    $("error").hidden = false;
    state.error = e.message;
  };
  const row = (table, cells, tag = "td") => {
    const tr = document.createElement("tr");
    for (const c of cells) {
      const td = document.createElement(tag);
      if (c instanceof Node) td.append(c);
      else td.textContent = c ?? "–";
      tr.append(td);
    }
    table.append(tr);
    return tr;
  };
  const study = () => $("study").value;

  async function dashboard() {
    const d = await api(`api/admin/dashboard/${encodeURIComponent(study())}`);
    state.dashboard = d;
    const pct = d.success_rate == null ? "–" : `${(100 * d.success_rate).toFixed(1)}%`;
    $("summary").textContent = `${d.submitted} submitted by ${d.participants} participants · success ${pct} · median ${d.median_steps ?? "–"} steps · ` +
      Object.entries(d.by_validation).map(([k, v]) => `${v} ${k}`).join(", ") + " · " + Object.entries(d.by_review).map(([k, v]) => `${v} ${k}`).join(", ");
    const max = Math.max(1, ...d.per_hour);
    $("per-hour").replaceChildren(...d.per_hour.map((n) => Object.assign(document.createElement("span"), { title: `${n}`, style: `height:${(100 * n) / max}%` })));
    const q = $("quotas");
    q.replaceChildren();
    row(q, ["episode", "submitted", "reserved", "quota"], "th");
    for (const e of d.quotas) row(q, [e.episode_id, e.submitted, e.reserved, e.quota]);
    $("dashboard").hidden = false;
  }

  async function list() {
    const f = new FormData($("filter"));
    const p = new URLSearchParams({ study: study() });
    for (const [k, v] of f) if (v) p.set(k, v);
    const { submissions } = await api(`api/admin/submissions?${p}`);
    state.submissions = submissions;
    const t = $("submissions");
    t.replaceChildren();
    row(t, ["", "recording", "participant", "episode", "steps", "validation", "success", "SPL", "review"], "th");
    for (const s of submissions) {
      const box = Object.assign(document.createElement("input"), { type: "checkbox", value: s.recording_id });
      const link = Object.assign(document.createElement("a"), { href: `review/${encodeURIComponent(s.recording_id)}`, textContent: s.recording_id });
      row(t, [box, link, s.participant, s.episode_id, s.steps, s.validation + (s.reason ? `: ${s.reason}` : ""), s.success == null ? null : s.success ? "yes" : "no", s.spl?.toFixed(3), s.review + (s.review_reason ? `: ${s.review_reason}` : "")]);
    }
    $("list").hidden = false;
  }

  async function people() {
    const { participants } = await api(`api/admin/participants/${encodeURIComponent(study())}`);
    state.participants = participants;
    const t = $("participants");
    t.replaceChildren();
    row(t, ["participant", "submitted", "valid", "flagged", "invalid", "approved", "rejected", "median steps", ""], "th");
    for (const p of participants) {
      const b = Object.assign(document.createElement("button"), { type: "button", textContent: p.blocked ? `unblock (${p.blocked_reason})` : "block" });
      b.onclick = () => {
        const reason = p.blocked ? null : prompt(`Block ${p.participant}: why?`);
        if (!p.blocked && !reason) return;
        api("api/admin/block", { participant: p.participant, reason }).then(people).catch(fail);
      };
      row(t, [p.participant, p.submitted, p.valid, p.flagged, p.invalid, p.approved, p.rejected, p.median_steps, b]);
    }
    $("people").hidden = false;
  }

  const refresh = () => Promise.all([dashboard(), list(), people()]).then(() => (state.ready = true));
  const selected = () => [...document.querySelectorAll("#submissions input:checked")].map((b) => b.value);
  const done = (what) => (r) => {
    $("list-status").textContent = `${what}: ${r.approved ?? r.reviewed}`;
    return refresh();
  };

  async function open() {
    const { studies } = await api("api/admin/studies");
    sessionStorage.setItem("homeseek:admin", token);
    $("login").hidden = true;
    $("studies").hidden = false;
    $("study").replaceChildren(...studies.map((s) => Object.assign(document.createElement("option"), { value: s.study, textContent: `${s.study} (${s.task}, ${s.episodes} episodes)` })));
    if (!studies.length) throw new Error("no studies yet: create one with `homeseek collect study`");
    $("study").onchange = () => refresh().catch(fail);
    $("filter").onsubmit = (e) => { e.preventDefault(); list().catch(fail); };
    $("approve-valid").onclick = () => api(`api/admin/approve-valid/${encodeURIComponent(study())}`, {}).then(done("approved")).catch(fail);
    $("approve-selected").onclick = () => api("api/admin/review", { ids: selected(), decision: "approve" }).then(done("approved")).catch(fail);
    $("reject-selected").onclick = () => api("api/admin/review", { ids: selected(), decision: "reject", reason: $("reject-reason").value }).then(done("rejected")).catch(fail);
    await refresh();
  }

  $("login-form").onsubmit = (e) => {
    e.preventDefault();
    token = $("token").value.trim();
    open().catch(fail);
  };
  if (token) open().catch(() => { $("login").hidden = false; });
})();
