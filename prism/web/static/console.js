/* PRISM feedback console: polls /api/state every second, renders the current checkpoint and the
 * live training progress, and posts the person's feedback. */
"use strict";
(() => {
  const { el, clear, api, fmtNum, fmtDuration, lineChart, legend, renderCode } = Prism;
  const $ = id => document.getElementById(id);

  let shownId = 0;          // checkpoint id currently rendered
  let sending = false;
  let lastState = null;
  let failures = 0;

  const KNOWN_PROGRESS = ["stage", "iteration", "candidate", "env_steps", "eta_s"];

  function setStatus(text, kind) {
    const b = $("status");
    b.textContent = text;
    b.className = "badge badge-" + kind;
  }

  // ------------------------------------------------------------------ progress
  function renderProgress(state) {
    const p = state.progress || {};
    const training = state.mode === "training";
    $("spinner").hidden = !training;
    $("progress").classList.toggle("active", training);
    $("p-stage").textContent = state.mode === "checkpoint" ? "waiting for feedback" : (p.stage !== undefined ? String(p.stage) : "–");
    let it = fmtNum(p.iteration);
    const totalIt = p.iterations !== undefined ? p.iterations : p.total_iterations;
    if (p.iteration !== undefined && totalIt !== undefined) it += " / " + fmtNum(totalIt);
    $("p-iteration").textContent = it;
    let cand = fmtNum(p.candidate);
    const totalC = p.num_candidates !== undefined ? p.num_candidates : p.candidates;
    if (p.candidate !== undefined && totalC !== undefined) cand += " / " + fmtNum(totalC);
    $("p-candidate").textContent = cand;
    $("p-env_steps").textContent = fmtNum(p.env_steps);
    $("p-eta_s").textContent = p.eta_s === undefined || p.eta_s === null ? "–" : fmtDuration(p.eta_s);

    const extra = $("p-extra");
    clear(extra);
    const skip = new Set(KNOWN_PROGRESS.concat(["iterations", "total_iterations", "num_candidates", "candidates"]));
    for (const [k, v] of Object.entries(p)) {
      if (skip.has(k) || v === null || typeof v === "object") continue;
      extra.append(el("span", { class: "chip" }, el("span", { class: "chip-k", text: k }), " ", el("span", { text: fmtNum(v) })));
    }
    $("p-age").textContent = state.progress_age_s === null || state.progress_age_s === undefined
      ? "" : "updated " + fmtDuration(state.progress_age_s) + " ago";
  }

  // ------------------------------------------------------------------ checkpoint
  function renderVideos(videos) {
    const box = $("videos");
    clear(box);
    const kinds = ["success", "failure"].concat(Object.keys(videos || {}).filter(k => k !== "success" && k !== "failure"));
    for (const kind of kinds) {
      const v = (videos || {})[kind];
      const fig = el("figure", { class: "video-fig video-" + kind });
      const cap = el("figcaption", {}, el("span", { class: "tag tag-" + kind, text: kind }));
      if (v && v.url) {
        const video = el("video", { src: v.url, controls: true, muted: true, loop: true, playsinline: true,
                                    preload: "auto", "data-kind": kind });
        video.muted = true;
        fig.append(video);
        cap.append(" ", el("span", { class: "muted", text: v.path }));
      } else {
        fig.append(el("div", { class: "video-missing", text: v ? "video not found: " + v.path : "no " + kind + " rollout recorded" }));
      }
      fig.append(cap);
      box.append(fig);
    }
  }

  function renderMetrics(metrics) {
    const box = $("metrics-plot");
    clear(box);
    const defs = [["success", "success", "#2563eb"], ["place_success", "place", "#16a34a"], ["upright_success", "upright", "#ea580c"]];
    const series = defs.map(([key, name, color]) => ({
      name, color, points: (metrics || []).map((m, i) => [m.iteration !== undefined ? m.iteration : i, m[key] === undefined ? null : m[key]]),
    }));
    box.append(lineChart(series, { yMin: 0, yMax: 1, percent: true, xLabel: "iteration", integerX: true, title: "success, place and upright rates over iterations" }));
    box.append(legend(series));

    const fm = $("failure-modes");
    clear(fm);
    const last = (metrics || [])[metrics.length - 1];
    if (last && last.failure_modes && Object.keys(last.failure_modes).length) {
      fm.append(el("h4", { text: "Failure modes (latest iteration)" }));
      const list = el("div", { class: "bars" });
      const entries = Object.entries(last.failure_modes).sort((a, b) => (b[1] || 0) - (a[1] || 0));
      for (const [name, rate] of entries) {
        const r = typeof rate === "number" ? Math.max(0, Math.min(1, rate)) : 0;
        list.append(el("div", { class: "bar-row" },
          el("span", { class: "bar-name", text: name }),
          el("span", { class: "bar-track" }, el("span", { class: "bar-fill", style: { width: (r * 100).toFixed(1) + "%" } })),
          el("span", { class: "bar-val", text: (r * 100).toFixed(0) + "%" })));
      }
      fm.append(list);
    }
  }

  function renderRewardCurves(curves) {
    const box = $("reward-curves");
    clear(box);
    const names = Object.keys(curves || {});
    if (!names.length) { box.append(el("p", { class: "muted", text: "no reward curves recorded" })); return; }
    names.forEach((name, i) => {
      const values = curves[name] || [];
      const series = [{ name, color: Prism.PALETTE[i % Prism.PALETTE.length], points: values.map((v, j) => [j + 1, v]) }];
      const last = values.length ? values[values.length - 1] : null;
      box.append(el("figure", { class: "mini" },
        el("figcaption", {}, el("span", { class: "mini-name", text: name }), el("span", { class: "mini-val", text: fmtNum(last) })),
        lineChart(series, { width: 300, height: 150, integerX: true, title: "reward component " + name })));
    });
  }

  function renderHistory(history) {
    const ol = $("history");
    clear(ol);
    (history || []).forEach(text => ol.append(el("li", { text: String(text) })));
    $("history-empty").hidden = (history || []).length > 0;
  }

  function renderCheckpoint(cp) {
    $("waiting-view").hidden = true;
    $("checkpoint-view").hidden = false;
    $("cp-cycle").textContent = String(cp.cycle);
    $("cp-iteration").textContent = String(cp.iteration);
    $("instruction").textContent = cp.instruction || "";
    if ($("intent")) $("intent").textContent = cp.intent || "";
    renderVideos(cp.videos);
    renderMetrics(cp.metrics || []);
    renderRewardCurves(cp.reward_curves || {});
    renderHistory(cp.feedback_history || []);
    renderCode($("code"), cp.best_code || "");
    $("feedback-text").value = "";
    $("form-msg").textContent = "";
    $("form-msg").className = "form-msg";
  }

  // ------------------------------------------------------------------ form
  function renderForm(state) {
    const open = state.waiting && state.checkpoint_id === shownId && !sending;
    $("feedback-text").disabled = !open;
    $("submit-btn").disabled = !open;
    $("accept-btn").disabled = !open;
    $("feedback-card").classList.toggle("attention", !!open);
    const ask = $("ask");
    if (state.waiting) {
      let t = "The loop is paused and waiting for your feedback on this checkpoint.";
      if (state.timeout_left_s !== null && state.timeout_left_s !== undefined) t += " It continues automatically in " + fmtDuration(state.timeout_left_s) + ".";
      ask.textContent = t;
    } else {
      ask.textContent = "Training is running; feedback will be asked for at the next checkpoint.";
    }
    const r = state.last_result;
    const msg = $("form-msg");
    if (!state.waiting && r && r.checkpoint_id === shownId && !sending) {
      if (r.source === "timeout") { msg.textContent = "No feedback in time: the loop continued automatically."; msg.className = "form-msg warn"; }
      else if (r.accept) { msg.textContent = "Policy accepted. The loop stops with the current best policy."; msg.className = "form-msg ok"; }
      else { msg.textContent = "Feedback received, training continues. Thank you!"; msg.className = "form-msg ok"; }
    }
  }

  async function send(accept) {
    if (sending || !lastState || !lastState.waiting) return;
    const text = $("feedback-text").value;
    if (!accept && !text.trim()) {
      $("form-msg").textContent = "Type some feedback first, or accept the policy.";
      $("form-msg").className = "form-msg warn";
      $("feedback-text").focus();
      return;
    }
    sending = true;
    renderForm(lastState);
    $("form-msg").textContent = "sending…";
    $("form-msg").className = "form-msg";
    try {
      await api("/api/feedback", { method: "POST", headers: { "Content-Type": "application/json" },
                                   body: JSON.stringify({ checkpoint_id: shownId, text, accept }) });
      $("feedback-text").value = "";
      lastState = Object.assign({}, lastState, { waiting: false, mode: "training",
        last_result: { checkpoint_id: shownId, source: "human", accept, text } });
    } catch (e) {
      $("form-msg").textContent = "Could not send: " + e.message;
      $("form-msg").className = "form-msg err";
      sending = false;
      renderForm(lastState);
      return;
    }
    sending = false;
    render(lastState);
  }

  /** While training, show the feedback just sent at the end of the history. */
  function renderPending(state) {
    const ol = $("history");
    for (const li of ol.querySelectorAll("li.pending")) li.remove();
    const r = state.last_result;
    if (!state.waiting && r && r.source === "human" && r.text && r.checkpoint_id === shownId) {
      ol.append(el("li", { class: "pending" }, el("span", { text: r.text }), " ", el("span", { class: "tag", text: "sent" })));
    }
    $("history-empty").hidden = ol.children.length > 0;
  }

  // ------------------------------------------------------------------ loop
  function render(state) {
    lastState = state;
    if (state.checkpoint && state.checkpoint_id !== shownId) {
      shownId = state.checkpoint_id;
      renderCheckpoint(state.checkpoint);
    }
    renderProgress(state);
    renderForm(state);
    renderPending(state);
    if (state.mode === "closed") setStatus("session closed", "idle");
    else if (state.mode === "checkpoint") setStatus("waiting for your feedback", "attention");
    else setStatus("training…", "busy");
    document.body.dataset.mode = state.mode;
  }

  async function poll() {
    try {
      const state = await api("/api/state");
      failures = 0;
      if (!sending) render(state);
    } catch (e) {
      failures += 1;
      if (failures > 1) setStatus(e.status === 403 ? "access denied (token)" : "disconnected", "error");
    }
    setTimeout(poll, 1000);
  }

  $("submit-btn").addEventListener("click", () => send(false));
  $("accept-btn").addEventListener("click", () => send(true));
  $("feedback-text").addEventListener("keydown", ev => {
    if (ev.key === "Enter" && (ev.ctrlKey || ev.metaKey)) { ev.preventDefault(); send(false); }
  });
  poll();
})();
