/* PRISM runs browser: lists the runs under the runs root with their key numbers and files. */
"use strict";
(() => {
  const { el, clear, api, fmtNum } = Prism;
  const $ = id => document.getElementById(id);
  let runs = [];

  function play(title, url) {
    $("player-wrap").hidden = false;
    $("player-title").textContent = title;
    const v = $("player");
    v.src = url;
    v.muted = true;
    v.play().catch(() => {});
    $("player-wrap").scrollIntoView({ block: "nearest" });
  }

  function row(run) {
    const keys = el("div", { class: "keynums" });
    for (const [k, v] of run.key_numbers || []) {
      keys.append(el("span", { class: "chip" }, el("span", { class: "chip-k", text: k }), " ", el("span", { text: fmtNum(v) })));
    }
    if (run.summary_error) keys.append(el("span", { class: "chip err", text: "summary.json unreadable (" + run.summary_error + ")" }));
    if (!(run.key_numbers || []).length && !run.summary_error) keys.append(el("span", { class: "muted", text: "no summary" }));

    const files = el("div", { class: "files" });
    if (run.report_url) files.append(el("a", { href: run.report_url, class: "link report-link", text: "report" }));
    if (run.summary_url) files.append(el("a", { href: run.summary_url, class: "link summary-link", text: "summary.json" }));
    if ((run.videos || []).length) {
      const det = el("details", { class: "vids" }, el("summary", { text: run.videos.length + " video" + (run.videos.length > 1 ? "s" : "") }));
      const ul = el("ul");
      for (const v of run.videos) {
        const a = el("a", { href: v.url, class: "video-link", text: v.name });
        a.addEventListener("click", ev => { ev.preventDefault(); play(run.name + " / " + v.name, v.url); });
        ul.append(el("li", {}, a));
      }
      det.append(ul);
      files.append(det);
    }
    const when = new Date(run.mtime * 1000);
    return el("tr", { "data-run": run.name },
      el("td", { class: "run-name" }, run.report_url ? el("a", { href: run.report_url, text: run.name }) : el("span", { text: run.name })),
      el("td", { class: "muted nowrap", text: when.toLocaleString() }),
      el("td", {}, keys),
      el("td", {}, files));
  }

  function render() {
    const f = $("filter").value.trim().toLowerCase();
    const tbody = $("runs");
    clear(tbody);
    const shown = runs.filter(r => !f || r.name.toLowerCase().includes(f));
    shown.forEach(r => tbody.append(row(r)));
    $("no-runs").hidden = shown.length > 0;
  }

  async function load() {
    try {
      const data = await api("/api/runs");
      runs = data.runs || [];
      $("root").textContent = data.root;
      $("status").textContent = runs.length + " run" + (runs.length === 1 ? "" : "s");
      $("status").className = "badge badge-idle";
      render();
    } catch (e) {
      $("status").textContent = e.status === 403 ? "access denied (token)" : "error: " + e.message;
      $("status").className = "badge badge-error";
    }
  }
  $("filter").addEventListener("input", render);
  $("player-close").addEventListener("click", () => { const v = $("player"); v.pause(); v.removeAttribute("src"); v.load(); $("player-wrap").hidden = true; });
  load();
})();
