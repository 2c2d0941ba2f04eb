/* PRISM web console: shared helpers (DOM building, API access, SVG charts, code view).
 * Data from the server is only ever put into the page through textContent / attributes,
 * never through innerHTML. */
"use strict";

const Prism = (() => {
  const SVG_NS = "http://www.w3.org/2000/svg";
  const token = new URLSearchParams(window.location.search).get("token") || "";

  /** el("div", {class: "x", text: "..."}, child, ...) */
  function el(tag, attrs, ...children) {
    const node = document.createElement(tag);
    setAttrs(node, attrs);
    for (const c of children) if (c !== null && c !== undefined) node.append(c);
    return node;
  }
  function svg(tag, attrs, ...children) {
    const node = document.createElementNS(SVG_NS, tag);
    setAttrs(node, attrs);
    for (const c of children) if (c !== null && c !== undefined) node.append(c);
    return node;
  }
  function setAttrs(node, attrs) {
    for (const [k, v] of Object.entries(attrs || {})) {
      if (v === null || v === undefined || v === false) continue;
      if (k === "text") node.textContent = String(v);
      else if (k === "style") Object.assign(node.style, v);   // CSSOM: allowed by the strict CSP
      else node.setAttribute(k, String(v));
    }
  }
  function clear(node) { while (node.firstChild) node.removeChild(node.firstChild); }

  function withToken(url) {
    if (!token) return url;
    const u = new URL(url, window.location.href);
    u.searchParams.set("token", token);
    return u.pathname + u.search;
  }
  async function api(path, options) {
    const opts = Object.assign({ cache: "no-store", credentials: "same-origin" }, options || {});
    opts.headers = Object.assign({}, opts.headers || {});
    if (token) opts.headers["X-Prism-Token"] = token;
    const res = await fetch(path, opts);
    let data = null;
    try { data = await res.json(); } catch (e) { data = null; }
    if (!res.ok) {
      const msg = (data && data.error) || (res.status + " " + res.statusText);
      const err = new Error(msg); err.status = res.status; throw err;
    }
    return data;
  }

  // ---------------------------------------------------------------- formatting
  function fmtNum(v, digits) {
    if (v === null || v === undefined || v === "") return "–";
    if (typeof v === "boolean") return v ? "yes" : "no";
    if (typeof v !== "number") return String(v);
    if (Number.isInteger(v)) return v.toLocaleString("en-US");
    const d = digits === undefined ? (Math.abs(v) >= 100 ? 1 : 3) : digits;
    return v.toLocaleString("en-US", { maximumFractionDigits: d });
  }
  function fmtDuration(s) {
    if (s === null || s === undefined || typeof s !== "number" || !isFinite(s)) return "–";
    s = Math.max(0, Math.round(s));
    const h = Math.floor(s / 3600), m = Math.floor((s % 3600) / 60), sec = s % 60;
    if (h) return h + "h " + String(m).padStart(2, "0") + "m";
    if (m) return m + "m " + String(sec).padStart(2, "0") + "s";
    return sec + "s";
  }

  // ---------------------------------------------------------------- charts
  const PALETTE = ["#2563eb", "#16a34a", "#ea580c", "#9333ea", "#0891b2", "#dc2626", "#ca8a04", "#db2777"];

  function niceTicks(lo, hi, n) {
    if (!(hi > lo)) { hi = lo + 1; }
    const span = hi - lo, raw = span / Math.max(1, n);
    const mag = Math.pow(10, Math.floor(Math.log10(raw)));
    const step = [1, 2, 2.5, 5, 10].map(f => f * mag).find(s => s >= raw) || raw;
    const ticks = [];
    for (let t = Math.ceil(lo / step - 1e-9) * step; t <= hi + step * 1e-6; t += step) ticks.push(+t.toFixed(10));
    return ticks;
  }
  function tickLabel(v) {
    const a = Math.abs(v);
    if (a >= 1e6) return (v / 1e6).toFixed(1).replace(/\.0$/, "") + "M";
    if (a >= 1e4) return (v / 1e3).toFixed(0) + "k";
    if (Number.isInteger(v)) return String(v);
    return String(+v.toPrecision(3));
  }

  /**
   * Line chart as inline SVG.
   * series: [{name, points: [[x, y], ...], color?}]; opts: {yMin, yMax, xLabel, yLabel, height,
   * width, percent, legend, integerX}
   */
  function lineChart(series, opts) {
    opts = opts || {};
    const W = opts.width || 560, H = opts.height || 240;
    const m = { l: 46, r: 12, t: 10, b: opts.xLabel ? 38 : 24 };
    const pts = series.flatMap(s => s.points.filter(p => p[1] !== null && p[1] !== undefined && isFinite(p[1])));
    const root = svg("svg", { viewBox: `0 0 ${W} ${H}`, class: "chart", role: "img",
                              "aria-label": opts.title || "chart", preserveAspectRatio: "xMidYMid meet" });
    if (!pts.length) {
      root.append(svg("text", { x: W / 2, y: H / 2, "text-anchor": "middle", class: "chart-empty", text: "no data yet" }));
      return root;
    }
    let xMin = Math.min(...pts.map(p => p[0])), xMax = Math.max(...pts.map(p => p[0]));
    if (xMax === xMin) { xMin -= 1; xMax += 1; }
    let yMin = opts.yMin !== undefined ? opts.yMin : Math.min(...pts.map(p => p[1]));
    let yMax = opts.yMax !== undefined ? opts.yMax : Math.max(...pts.map(p => p[1]));
    if (opts.yMin === undefined && opts.yMax === undefined) {
      const pad = (yMax - yMin) * 0.08 || Math.abs(yMax) * 0.1 || 1;
      yMin -= pad; yMax += pad;
    }
    const X = x => m.l + (x - xMin) / (xMax - xMin) * (W - m.l - m.r);
    const Y = y => H - m.b - (y - yMin) / (yMax - yMin) * (H - m.t - m.b);

    const grid = svg("g", { class: "grid" });
    for (const t of niceTicks(yMin, yMax, H < 200 ? 5 : 4)) {
      if (t < yMin - 1e-9 || t > yMax + 1e-9) continue;
      grid.append(svg("line", { x1: m.l, x2: W - m.r, y1: Y(t), y2: Y(t) }));
      grid.append(svg("text", { x: m.l - 6, y: Y(t) + 4, "text-anchor": "end", class: "tick",
                                text: opts.percent ? Math.round(t * 100) + "%" : tickLabel(t) }));
    }
    let xt = niceTicks(xMin, xMax, Math.min(8, Math.max(2, Math.round(xMax - xMin))));
    if (opts.integerX) xt = xt.filter(t => Number.isInteger(t));
    for (const t of xt) {
      if (t < xMin - 1e-9 || t > xMax + 1e-9) continue;
      grid.append(svg("text", { x: X(t), y: H - m.b + 16, "text-anchor": "middle", class: "tick", text: tickLabel(t) }));
    }
    root.append(grid);
    root.append(svg("line", { x1: m.l, x2: W - m.r, y1: H - m.b, y2: H - m.b, class: "axis" }));
    root.append(svg("line", { x1: m.l, x2: m.l, y1: m.t, y2: H - m.b, class: "axis" }));
    if (opts.xLabel) root.append(svg("text", { x: (m.l + W - m.r) / 2, y: H - 4, "text-anchor": "middle", class: "axis-label", text: opts.xLabel }));

    series.forEach((s, i) => {
      const color = s.color || PALETTE[i % PALETTE.length];
      const good = s.points.filter(p => p[1] !== null && p[1] !== undefined && isFinite(p[1]));
      const g = svg("g", { class: "series", "data-name": s.name });
      if (good.length > 1) {
        g.append(svg("polyline", { points: good.map(p => `${X(p[0]).toFixed(1)},${Y(p[1]).toFixed(1)}`).join(" "),
                                   fill: "none", stroke: color, "stroke-width": 2.2, "stroke-linejoin": "round" }));
      }
      for (const p of good) {
        const c = svg("circle", { cx: X(p[0]).toFixed(1), cy: Y(p[1]).toFixed(1), r: good.length > 30 ? 1.8 : 3.2, fill: color });
        c.append(svg("title", { text: `${s.name} @ ${tickLabel(p[0])}: ${opts.percent ? (p[1] * 100).toFixed(1) + "%" : fmtNum(p[1])}` }));
        g.append(c);
      }
      root.append(g);
    });
    return root;
  }

  function legend(series) {
    const box = el("div", { class: "legend" });
    series.forEach((s, i) => {
      box.append(el("span", { class: "legend-item" },
        el("span", { class: "swatch", style: { background: s.color || PALETTE[i % PALETTE.length] } }),
        el("span", { text: s.name })));
    });
    return box;
  }

  // ---------------------------------------------------------------- code view
  const PY_KW = new Set(("False None True and as assert async await break class continue def del elif else except " +
    "finally for from global if import in is lambda nonlocal not or pass raise return try while with yield").split(" "));
  const PY_BUILTIN = new Set("abs all any bool dict enumerate float int len list max min print range round sum tuple zip np math".split(" "));
  const TOKEN_RE = /(#[^\n]*)|("""[\s\S]*?"""|'''[\s\S]*?'''|"(?:\\.|[^"\\\n])*"|'(?:\\.|[^'\\\n])*')|(\b\d+(?:\.\d*)?(?:[eE][-+]?\d+)?\b)|([A-Za-z_]\w*)/g;

  /** Fill `pre` with Python source, lightly highlighted; pre.textContent === code exactly. */
  function renderCode(pre, code) {
    clear(pre);
    const frag = document.createDocumentFragment();
    let line = el("span", { class: "ln" });
    const pushText = (text, cls) => {
      const parts = text.split("\n");
      parts.forEach((part, i) => {
        if (i > 0) { frag.append(line); frag.append("\n"); line = el("span", { class: "ln" }); }
        if (part) line.append(cls ? el("span", { class: cls, text: part }) : document.createTextNode(part));
      });
    };
    let last = 0, mt;
    TOKEN_RE.lastIndex = 0;
    while ((mt = TOKEN_RE.exec(code)) !== null) {
      if (mt.index > last) pushText(code.slice(last, mt.index), null);
      let cls = null;
      if (mt[1]) cls = "tok-com"; else if (mt[2]) cls = "tok-str"; else if (mt[3]) cls = "tok-num";
      else if (mt[4]) cls = PY_KW.has(mt[4]) ? "tok-kw" : (PY_BUILTIN.has(mt[4]) ? "tok-bi" : null);
      if (mt[4] && !cls && code.slice(TOKEN_RE.lastIndex).match(/^\s*\(/) && /\bdef\s+$/.test(code.slice(Math.max(0, mt.index - 8), mt.index))) cls = "tok-fn";
      pushText(mt[0], cls);
      last = TOKEN_RE.lastIndex;
    }
    if (last < code.length) pushText(code.slice(last), null);
    frag.append(line);
    pre.append(frag);
  }

  return { token, el, svg, clear, api, withToken, fmtNum, fmtDuration, lineChart, legend, renderCode, PALETTE };
})();
