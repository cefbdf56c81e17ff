/* swgcad report.html: interactive SVG plots and sortable tables, no library, no network.
 * The data is the JSON in <script id="swgcad-data">: report.json (and optimize.json,
 * strength.json, tolerance.json when they were there) exactly as written.
 * Each plot keeps its scales on the <svg> (data-x-domain, data-y-domain, data-plot) and each
 * series path its name (data-series), so a test can read the drawn values back. */
(function () {
  "use strict";
  const NS = "http://www.w3.org/2000/svg";
  const DATA = JSON.parse(document.getElementById("swgcad-data").textContent);
  const SW = (window.SWGCAD = { data: DATA, charts: {}, tables: {}, errors: [] });
  const COLOURS = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f"];

  function el(tag, attrs, parent) {
    const e = document.createElementNS(NS, tag);
    for (const k in attrs || {}) e.setAttribute(k, attrs[k]);
    if (parent) parent.appendChild(e);
    return e;
  }
  function h(tag, attrs, parent, text) {
    const e = document.createElement(tag);
    for (const k in attrs || {}) e.setAttribute(k, attrs[k]);
    if (text !== undefined) e.textContent = text;
    if (parent) parent.appendChild(e);
    return e;
  }
  const finite = (v) => typeof v === "number" && isFinite(v);
  function wrap(text, width) {  // legend lines of at most ``width`` characters, at spaces
    const out = [];
    for (const para of text.split("\n")) {
      let line = "";
      for (const w of para.split(" ")) {
        if (line && (line + " " + w).length > width) { out.push(line); line = w; } else line = line ? line + " " + w : w;
      }
      out.push(line);
    }
    return out;
  }
  function fmt(v, d) {
    if (v === null || v === undefined) return "–";
    if (typeof v !== "number") return String(v);
    if (!isFinite(v)) return String(v);
    const a = Math.abs(v);
    if (a !== 0 && (a < 1e-3 || a >= 1e6)) return v.toExponential(d === undefined ? 3 : d);
    return v.toFixed(d === undefined ? (a >= 100 ? 2 : a >= 1 ? 4 : 5) : d);
  }
  function niceTicks(lo, hi, n) {
    if (!(hi > lo)) return [lo];
    const step0 = (hi - lo) / Math.max(n, 1);
    const mag = Math.pow(10, Math.floor(Math.log10(step0)));
    const step = [1, 2, 2.5, 5, 10].map((m) => m * mag).find((s) => s >= step0) || 10 * mag;
    const out = [];
    for (let v = Math.ceil(lo / step) * step; v <= hi + step * 1e-9; v += step) out.push(Math.abs(v) < step * 1e-9 ? 0 : v);
    return out;
  }
  function tickText(v, ticks) {
    const step = ticks.length > 1 ? Math.abs(ticks[1] - ticks[0]) : Math.abs(v) || 1;
    let d = Math.max(0, Math.min(8, -Math.floor(Math.log10(step) + 1e-9)));
    while (d < 8 && Math.abs(step * Math.pow(10, d) - Math.round(step * Math.pow(10, d))) > 1e-6) d++;  // 0.25 needs 2
    return Math.abs(v) >= 1e5 || (step < 1e-4 && v !== 0) ? v.toExponential(2) : v.toFixed(d);
  }

  /* A line / point / bar plot.  spec: {id, title, xlabel, ylabel, series: [{name, x, y, mode:
   * "line"|"points"|"bars", color, dash, width, r, hollow}], band: {lo, hi, label}, xdomain, ydomain} */
  function chart(container, spec) {
    const W = 900, H = spec.height || 380, M = { l: 74, r: 16, t: 30, b: 46 };
    const LEG = 230;  // the legend sits right of the plot, off the data
    const pw = W - M.l - M.r - LEG, ph = H - M.t - M.b;
    container.innerHTML = "";
    const svg = el("svg", { viewBox: `0 0 ${W} ${H}`, role: "img", "aria-label": spec.title || "" }, container);
    svg.dataset.chart = spec.id;
    const tip = h("div", { class: "tip" }, container);
    const series = spec.series.map((s, i) => Object.assign({ color: COLOURS[i % COLOURS.length], mode: "line", on: true }, s));
    function extent(axis, only) {
      let lo = Infinity, hi = -Infinity;
      for (const s of series) {
        if (!s.on && only) continue;
        const a = s[axis];
        for (let i = 0; i < a.length; i++) if (finite(a[i]) && finite(s[axis === "x" ? "y" : "x"][i])) { lo = Math.min(lo, a[i]); hi = Math.max(hi, a[i]); }
        if (s.mode === "bars" && axis === "x" && s.x2) for (const v of s.x2) if (finite(v)) hi = Math.max(hi, v);
        if (s.mode === "bars" && axis === "y") lo = Math.min(lo, 0);
        if (s.ylo && axis === "y") for (const v of s.ylo) if (finite(v)) lo = Math.min(lo, v);
        if (s.yhi && axis === "y") for (const v of s.yhi) if (finite(v)) hi = Math.max(hi, v);
      }
      if (spec.band && axis === "y") { lo = Math.min(lo, spec.band.lo); hi = Math.max(hi, spec.band.hi); }
      if (!isFinite(lo)) { lo = 0; hi = 1; }
      if (hi - lo < 1e-12 * Math.max(1, Math.abs(lo))) { const c = lo; lo = c - (Math.abs(c) * 0.05 || 0.5); hi = c + (Math.abs(c) * 0.05 || 0.5); }
      const pad = (hi - lo) * (axis === "y" ? 0.06 : 0.02);
      return [lo - pad, hi + pad];
    }
    const home = { x: spec.xdomain || extent("x"), y: spec.ydomain || extent("y") };
    let dom = { x: home.x.slice(), y: home.y.slice() };
    const sx = (v) => M.l + ((v - dom.x[0]) / (dom.x[1] - dom.x[0])) * pw;
    const sy = (v) => M.t + ph - ((v - dom.y[0]) / (dom.y[1] - dom.y[0])) * ph;
    const ix = (p) => dom.x[0] + ((p - M.l) / pw) * (dom.x[1] - dom.x[0]);
    const iy = (p) => dom.y[0] + ((M.t + ph - p) / ph) * (dom.y[1] - dom.y[0]);
    el("defs", {}, svg).innerHTML = `<clipPath id="clip-${spec.id}"><rect x="${M.l}" y="${M.t}" width="${pw}" height="${ph}"/></clipPath>`;
    const gGrid = el("g", { class: "grid" }, svg);
    const gBand = el("g", { "clip-path": `url(#clip-${spec.id})` }, svg);
    const gData = el("g", { "clip-path": `url(#clip-${spec.id})`, class: "data" }, svg);
    const gAxis = el("g", { class: "axis" }, svg);
    const gSel = el("g", {}, svg);
    const gLeg = el("g", { class: "legend", transform: `translate(${M.l + pw + 14},${M.t + 4})` }, svg);
    if (spec.title) el("text", { x: M.l, y: 18, class: "title" }, svg).textContent = spec.title;
    el("text", { x: M.l + pw / 2, y: H - 8, "text-anchor": "middle", class: "label" }, svg).textContent = spec.xlabel || "";
    el("text", { transform: `translate(16,${M.t + ph / 2}) rotate(-90)`, "text-anchor": "middle", class: "label" }, svg).textContent = spec.ylabel || "";
    const cross = el("line", { stroke: "#999", "stroke-dasharray": "3,3", y1: M.t, y2: M.t + ph, visibility: "hidden" }, svg);
    function draw() {
      svg.setAttribute("data-x-domain", dom.x.join(","));
      svg.setAttribute("data-y-domain", dom.y.join(","));
      svg.setAttribute("data-plot", [M.l, M.t, pw, ph].join(","));
      gGrid.innerHTML = gAxis.innerHTML = gBand.innerHTML = gData.innerHTML = "";
      const xt = niceTicks(dom.x[0], dom.x[1], 8), yt = niceTicks(dom.y[0], dom.y[1], 6);
      for (const v of xt) {
        el("line", { x1: sx(v), x2: sx(v), y1: M.t, y2: M.t + ph }, gGrid);
        el("text", { x: sx(v), y: M.t + ph + 16, "text-anchor": "middle" }, gAxis).textContent = tickText(v, xt);
      }
      for (const v of yt) {
        el("line", { x1: M.l, x2: M.l + pw, y1: sy(v), y2: sy(v) }, gGrid);
        el("text", { x: M.l - 6, y: sy(v) + 4, "text-anchor": "end" }, gAxis).textContent = tickText(v, yt);
      }
      el("rect", { x: M.l, y: M.t, width: pw, height: ph, fill: "none", stroke: "#444" }, gAxis);
      if (dom.y[0] < 0 && dom.y[1] > 0) el("line", { x1: M.l, x2: M.l + pw, y1: sy(0), y2: sy(0), stroke: "#222", "stroke-width": 0.8 }, gGrid);
      if (spec.band) {
        const y0 = sy(spec.band.hi), y1 = sy(spec.band.lo);
        el("rect", { x: M.l, y: y0, width: pw, height: Math.max(y1 - y0, 0.5), fill: "#8c8c8c", "fill-opacity": 0.22, "data-band": `${spec.band.lo},${spec.band.hi}` }, gBand);
      }
      for (const s of series) {
        if (!s.on) continue;
        if (s.ylo && s.yhi) {  // a filled interval (confidence band) under the line
          let d = "";
          for (let i = 0; i < s.x.length; i++) d += (i ? "L" : "M") + sx(s.x[i]).toFixed(2) + "," + sy(s.yhi[i]).toFixed(2);
          for (let i = s.x.length - 1; i >= 0; i--) d += "L" + sx(s.x[i]).toFixed(2) + "," + sy(s.ylo[i]).toFixed(2);
          el("path", { d: d + "Z", fill: s.color, "fill-opacity": 0.15, stroke: "none" }, gData);
        }
        if (s.mode === "line") {
          let d = "", pen = false;
          for (let i = 0; i < s.x.length; i++) {
            if (!finite(s.x[i]) || !finite(s.y[i])) { pen = false; continue; }
            d += (pen ? "L" : "M") + sx(s.x[i]).toFixed(2) + "," + sy(s.y[i]).toFixed(2);
            pen = true;
          }
          el("path", { d, fill: "none", stroke: s.color, "stroke-width": s.width || 1.5, "stroke-dasharray": s.dash || "", "data-series": s.name, "data-n": s.x.length }, gData);
          if (s.markers) for (let i = 0; i < s.x.length; i++) if (finite(s.y[i])) el("circle", { cx: sx(s.x[i]), cy: sy(s.y[i]), r: 3.5, fill: s.color }, gData);
        } else if (s.mode === "points") {
          // one path of tiny squares: thousands of points stay light
          let d = "";
          const r = s.r || 1.6;
          for (let i = 0; i < s.x.length; i++) {
            if (!finite(s.x[i]) || !finite(s.y[i])) continue;
            const X = sx(s.x[i]), Y = sy(s.y[i]);
            d += `M${(X - r).toFixed(2)},${(Y - r).toFixed(2)}h${2 * r}v${2 * r}h${-2 * r}Z`;
          }
          el("path", s.hollow ? { d, fill: "none", stroke: s.color, "stroke-width": 0.8, "data-series": s.name, "data-n": s.x.length }
                              : { d, fill: s.color, "data-series": s.name, "data-n": s.x.length }, gData);
        } else if (s.mode === "bars") {
          let d = "";
          for (let i = 0; i < s.x.length; i++) {
            const x0 = sx(s.x[i]), x1 = sx(s.x2[i]), y = sy(s.y[i]), y0 = sy(0);
            d += `M${x0.toFixed(2)},${y0.toFixed(2)}V${y.toFixed(2)}H${x1.toFixed(2)}V${y0.toFixed(2)}Z`;
          }
          el("path", { d, fill: s.color, "fill-opacity": 0.75, stroke: "#fff", "stroke-width": 0.5, "data-series": s.name, "data-n": s.x.length }, gData);
        }
      }
    }
    // legend: click to hide / show a series
    let ly = 0;
    const legendItems = series.map((s) => ({ name: s.name, color: s.color, mode: s.mode, dash: s.dash, hollow: s.hollow, s }));
    if (spec.band) legendItems.push({ name: spec.band.label, color: "#8c8c8c", mode: "band" });
    for (const it of legendItems) {
      const g = el("g", { transform: `translate(0,${ly})` }, gLeg);
      if (it.mode === "line") el("line", { x1: 0, x2: 22, y1: 0, y2: 0, stroke: it.color, "stroke-width": 2, "stroke-dasharray": it.dash || "" }, g);
      else if (it.mode === "band") el("rect", { x: 0, y: -6, width: 22, height: 12, fill: it.color, "fill-opacity": 0.3 }, g);
      else el("rect", { x: 6, y: -5, width: 10, height: 10, fill: it.hollow ? "none" : it.color, stroke: it.color }, g);
      const lines = wrap(String(it.name), 30);
      lines.forEach((t, k) => { el("text", { x: 28, y: 4 + 13 * k }, g).textContent = t; });
      ly += 13 * lines.length + 7;
      if (it.s) g.addEventListener("click", () => { it.s.on = !it.s.on; g.classList.toggle("off", !it.s.on); draw(); });
    }
    // hover: the nearest point of each visible series
    function nearest(s, X, Y) {
      let best = -1, bd = Infinity;
      for (let i = 0; i < s.x.length; i++) {
        if (!finite(s.x[i]) || !finite(s.y[i])) continue;
        const dx = sx(s.x[i]) - X, dy = s.mode === "line" ? 0 : sy(s.y[i]) - Y;
        const d = dx * dx + dy * dy;
        if (d < bd) { bd = d; best = i; }
      }
      return [best, Math.sqrt(bd)];
    }
    function pointer(ev) {
      const r = svg.getBoundingClientRect();
      return [((ev.clientX - r.left) / r.width) * W, ((ev.clientY - r.top) / r.height) * H, r];
    }
    let drag = null;
    const selRect = el("rect", { fill: "#1f77b4", "fill-opacity": 0.12, stroke: "#1f77b4", visibility: "hidden" }, gSel);
    svg.addEventListener("mousemove", (ev) => {
      const [X, Y, r] = pointer(ev);
      if (drag) {
        selRect.setAttribute("x", Math.min(drag[0], X)); selRect.setAttribute("y", Math.min(drag[1], Y));
        selRect.setAttribute("width", Math.abs(X - drag[0])); selRect.setAttribute("height", Math.abs(Y - drag[1]));
        selRect.setAttribute("visibility", "visible");
      }
      if (X < M.l || X > M.l + pw || Y < M.t || Y > M.t + ph) { tip.style.display = "none"; cross.setAttribute("visibility", "hidden"); return; }
      const rows = [];
      for (const s of series) {
        if (!s.on) continue;
        const [i, d] = nearest(s, X, Y);
        if (i < 0 || (s.mode !== "line" && d > 14)) continue;
        rows.push(`<span style="color:${s.color}">■</span> ${String(s.name).split("\n")[0]}: ${spec.xname || "x"} = ${fmt(s.x[i])}, ${spec.yname || "y"} = ${fmt(s.y[i])}`
          + (s.labels ? ` (${s.labels[i]})` : ""));
      }
      cross.setAttribute("x1", X); cross.setAttribute("x2", X); cross.setAttribute("visibility", "visible");
      if (!rows.length) { tip.style.display = "none"; return; }
      tip.innerHTML = rows.join("<br>");
      tip.style.display = "block";
      const px = ((X / W) * r.width), py = ((Y / H) * r.height);
      tip.style.left = Math.min(px + 14, r.width - tip.offsetWidth - 4) + "px";
      tip.style.top = Math.max(py - tip.offsetHeight - 8, 0) + "px";
    });
    svg.addEventListener("mouseleave", () => { tip.style.display = "none"; cross.setAttribute("visibility", "hidden"); });
    svg.addEventListener("mousedown", (ev) => { const [X, Y] = pointer(ev); if (X >= M.l && X <= M.l + pw) drag = [X, Y]; ev.preventDefault(); });
    window.addEventListener("mouseup", (ev) => {
      if (!drag) return;
      const [X, Y] = pointer(ev);
      selRect.setAttribute("visibility", "hidden");
      if (Math.abs(X - drag[0]) > 6) {
        const nx = [ix(Math.min(X, drag[0])), ix(Math.max(X, drag[0]))];
        const ny = Math.abs(Y - drag[1]) > 6 ? [iy(Math.max(Y, drag[1])), iy(Math.min(Y, drag[1]))] : dom.y;
        dom = { x: nx, y: ny };
        tip.style.display = "none"; cross.setAttribute("visibility", "hidden");
        draw();
      }
      drag = null;
    });
    svg.addEventListener("dblclick", () => { dom = { x: home.x.slice(), y: home.y.slice() }; draw(); });
    draw();
    SW.charts[spec.id] = { spec, svg, domain: () => dom };
    return svg;
  }

  /* A sortable table: columns [{key, label, digits}], rows [{...}] */
  function table(container, id, columns, rows) {
    const wrap = h("div", { class: "scroll" }, container);
    const t = h("table", { class: "data", id }, wrap);
    const thead = h("thead", {}, t), tr = h("tr", {}, thead), tbody = h("tbody", {}, t);
    let order = { key: null, dir: 1 };
    function fill() {
      tbody.innerHTML = "";
      for (const r of rows) {
        const row = h("tr", {}, tbody);
        for (const c of columns) {
          const v = r[c.key];
          const td = h("td", { "data-key": c.key, "data-value": v === null || v === undefined ? "" : String(v) }, row, typeof v === "number" ? fmt(v, c.digits) : String(v));
          if (typeof v !== "number") td.className = "text";
          else if (c.signed && v < 0) td.className = "neg";
        }
      }
    }
    columns.forEach((c) => {
      const th = h("th", { "data-key": c.key, scope: "col", "aria-sort": "none" }, tr, c.label);
      th.addEventListener("click", () => {
        order = { key: c.key, dir: order.key === c.key ? -order.dir : 1 };
        rows.sort((a, b) => {
          const x = a[c.key], y = b[c.key];
          if (typeof x === "number" && typeof y === "number") return order.dir * (x - y);
          return order.dir * String(x).localeCompare(String(y));
        });
        for (const o of tr.children) o.setAttribute("aria-sort", "none");
        th.setAttribute("aria-sort", order.dir > 0 ? "ascending" : "descending");
        fill();
      });
    });
    fill();
    SW.tables[id] = { columns, rows };
    return t;
  }

  function show(id) { document.getElementById(id).classList.remove("hidden"); }
  function histogram(values, nbins) {
    const v = values.filter(finite);
    if (!v.length) return { x: [], x2: [], y: [] };
    let lo = Math.min(...v), hi = Math.max(...v);
    if (hi === lo) { lo -= 0.5; hi += 0.5; }
    const n = nbins || Math.max(8, Math.min(40, Math.round(Math.sqrt(v.length) * 1.5)));
    const w = (hi - lo) / n, y = new Array(n).fill(0);
    for (const a of v) y[Math.min(n - 1, Math.floor((a - lo) / w))]++;
    return { x: y.map((_, i) => lo + i * w), x2: y.map((_, i) => lo + (i + 1) * w), y };
  }

  function build() {
    const rep = DATA.report || {}, names = Object.keys(rep);
    const toc = document.getElementById("toc");
    if (names.length) analysis(rep, names);
    cadSection();
    sideFiles();
    for (const sec of document.querySelectorAll("main > section")) {
      if (sec.classList.contains("hidden")) continue;
      const a = h("a", { href: "#" + sec.id }, toc, sec.querySelector("h2").textContent);
      a.dataset.section = sec.id;
    }
    SW.ready = true;
  }

  function cadSection() {  // cad_report.json of swgcad design: the parts' report and the files
    const cad = DATA.cad;
    if (!cad) return;
    show("cad");
    const rows = Object.entries(cad.parts || {}).map(([k, v]) => ({ quantity: k, value: typeof v === "object" && v !== null ? JSON.stringify(v) : v }));
    table(document.getElementById("cad-table"), "cad-parts", [{ key: "quantity", label: "quantity" }, { key: "value", label: "value" }], rows);
    const files = ((cad.exports || {}).files || []).map((f) => String(f).split("/").pop());
    if (files.length) {
      const p = h("p", { class: "note" }, document.getElementById("cad-files"), "files written beside this page: ");
      files.forEach((f, i) => { const a = h("a", { href: encodeURIComponent(f) }, p, f); if (i < files.length - 1) p.appendChild(document.createTextNode(", ")); });
    }
  }

  function analysis(rep, names) {
    for (const id of ["summary", "backlash", "conjugate", "teeth"]) show(id);
    // summary: the rows of report.md, one column per design
    const sumRows = [];
    const first = rep[names[0]];
    (first.summary_rows || []).forEach((r, i) => {
      const row = { quantity: r[0] };
      names.forEach((n) => { row[n] = (rep[n].summary_rows || [])[i] ? rep[n].summary_rows[i][1] : ""; });
      sumRows.push(row);
    });
    table(document.getElementById("summary-table"), "summary", [{ key: "quantity", label: "quantity" }, ...names.map((n) => ({ key: n, label: n }))], sumRows);
    // backlash against ψ, per flank and design, with the solver's resolution band ±ε
    const eps = Math.max(...names.map((n) => (rep[n].settings || {}).clear_tol_um || 0));
    const band = eps > 0 ? { lo: -eps, hi: eps, label: `solver resolution ±ε = ±${fmt(eps, 3)} µm (inside: contact; below −ε: interference)` } : null;
    const sB = [], sC = [];
    names.forEach((n, k) => {
      const b = rep[n].backlash, c = COLOURS[k % COLOURS.length];
      sB.push({ name: `${n}: right flank`, x: b.psi_deg, y: b.J_right_um, color: c });
      sB.push({ name: `${n}: left flank`, x: b.psi_deg, y: b.J_left_um, color: c, dash: "5,3" });
      sC.push({ name: `${n}: right flank`, x: b.phi1_deg, y: b.j_right_um, color: c });
      if (b.j_left_um) sC.push({ name: `${n}: left flank`, x: b.phi1_deg, y: b.j_left_um, color: c, dash: "5,3" });
    });
    chart(document.getElementById("chart-backlash"), { id: "backlash", title: "backlash J(ψ) over a WG revolution: min over the engaged teeth", xlabel: "wave-generator angle ψ (deg)", ylabel: "backlash J(ψ) (µm)", xname: "ψ", yname: "J", series: sB, band });
    chart(document.getElementById("chart-clearance"), { id: "clearance", title: "clearance of one tooth along its path (every tooth follows it; shown up to 25 µm)", xlabel: "tooth position φ1 (deg from the WG major axis)", ylabel: "flank clearance j(φ1) (µm)", xname: "φ1", yname: "j", series: sC, band,
      ydomain: [Math.min(-2 * eps, ...sC.map((s) => Math.min(...s.y.filter(finite)))) - 0.5, 25] });
    // conjugate zones, per design
    const cz = document.getElementById("charts-conjugate");
    names.forEach((n) => {
      const c = rep[n].conjugate;
      if (!c) return;
      const box = h("div", { class: "chart", id: `chart-conjugate-${n}` }, cz);
      const ser = [];
      [[1, "#1f77b4", "#8fbbd9"], [2, "#d62728", "#eb9293"], [3, "#9467bd", "#c9b3de"]].forEach(([br, col, light]) => {
        const roman = br < 3 ? "I".repeat(br) : String(br);
        for (const on of [false, true]) {
          const idx = c.branch.map((b, i) => (b === br && c.on_cs[i] === on ? i : -1)).filter((i) => i >= 0);
          if (!idx.length) continue;
          ser.push({ name: `branch ${roman}: ${on ? "on" : "not on"} the CS`, x: idx.map((i) => c.s_mm[i]), y: idx.map((i) => c.phi1_deg[i]),
                     mode: "points", color: on ? col : light, hollow: !on, r: on ? 1.7 : 1.5 });
        }
      });
      chart(box, { id: `conjugate-${n}`, title: `${n}: conjugate angle along the flank (mapping ${c.mapping})`, xlabel: "s (mm, from the tip A)", ylabel: "conjugate angle φ1* (deg)", xname: "s", yname: "φ1*", series: ser });
    });
    // per-tooth clearance at ψ = 0: a plot against the tooth position, then the table
    const tt = document.getElementById("tables-teeth");
    const sT = [];
    names.forEach((n, k) => {
      const pt = rep[n].per_tooth || [], c = COLOURS[k % COLOURS.length];
      const labels = pt.map((r) => `tooth ${r.tooth}`);
      sT.push({ name: `${n}: right flank`, x: pt.map((r) => r.phi_deg), y: pt.map((r) => r.j_right_um), mode: "points", r: 2.6, color: c, labels });
      sT.push({ name: `${n}: left flank`, x: pt.map((r) => r.phi_deg), y: pt.map((r) => r.j_left_um), mode: "points", r: 2.6, color: c, hollow: true, labels });
    });
    chart(h("div", { class: "chart", id: "chart-teeth" }, tt), { id: "teeth", title: "clearance of each tooth at ψ = 0 (shown up to 25 µm)", xlabel: "tooth position φ (deg from the WG major axis)", ylabel: "flank clearance (µm)", xname: "φ", yname: "j", series: sT, band,
      ydomain: [Math.min(-2 * eps, ...sT.map((s) => Math.min(...s.y.filter(finite)))) - 0.5, 25] });
    names.forEach((n) => {
      const rows = (rep[n].per_tooth || []).map((r) => Object.assign({}, r));
      h("h3", {}, tt, `${n}: ${rows.length} teeth reaching above the CS tip circle (tooth 0 on the major axis)`);
      table(tt, `teeth-${n}`, [{ key: "tooth", label: "tooth", digits: 0 }, { key: "phi_deg", label: "φ (deg)", digits: 3 }, { key: "phi1_deg", label: "φ1 (deg)", digits: 3 },
        { key: "j_right_um", label: "j right (µm)", digits: 4, signed: true }, { key: "j_left_um", label: "j left (µm)", digits: 4, signed: true }], rows);
    });
  }

  function sideFiles() {
    // Pareto front (optimize.json)
    const opt = DATA.optimize;
    if (opt && opt.pareto && opt.pareto.J_um) {
      show("pareto");
      const p = opt.pareto, n = p.J_um.length;
      const ser = [{ name: `NSGA-II front (${n} non-dominated point${n === 1 ? "" : "s"})`, x: p.J_um, y: p.h_e_mm, markers: true, color: "#1f77b4",
                     labels: p.J_um.map((_, i) => (p.names || []).map((k, j) => `${k}=${fmt(p.x[i][j], 4)}`).join(", ")) }];
      const s = opt.summary || {};
      const ks = Object.keys(s);
      ks.forEach((k, i) => { if (s[k] && finite(s[k].effective_height_mm)) ser.push({ name: i === 0 ? `initial: ${k}` : `optimized: ${k}`, x: [Math.max(s[k].g2_um || 0, 0)], y: [s[k].effective_height_mm], mode: "points", r: 5, hollow: true, color: i ? "#ff7f0e" : "#2ca02c" }); });
      chart(document.getElementById("chart-pareto"), { id: "pareto", title: n === 1 ? "the front has a single point: no other design in the run trades backlash against height" : "trade-off of backlash and meshing height",
        xlabel: `backlash metric J = ${(opt.settings || {}).metric || ""} (µm)`, ylabel: "effective meshing height h_e (mm)", xname: "J", yname: "h_e", series: ser });
    }
    // strength (strength.json)
    const st = DATA.strength;
    if (st) {
      show("strength");
      const ul = document.getElementById("strength-lines");
      for (const line of st.lines || []) h("li", {}, ul, line);
      const sf = st.stiffness;
      if (sf && sf.torques_Nm) chart(document.getElementById("chart-stiffness"), { id: "stiffness", title: "torsional stiffness: output wind-up against torque", xlabel: "output torque (N·m)", ylabel: "mean wind-up θ (arcsec)", xname: "T", yname: "θ",
        series: [{ name: "wind-up", x: sf.torques_Nm, y: sf.theta_mean_rad.map((v) => (finite(v) ? (v * 180 * 3600) / Math.PI : null)), markers: false }] });
    }
    // tolerances (tolerance.json)
    const tol = DATA.tolerance;
    if (tol) {
      show("tolerance");
      const s = tol.summary || {}, box = document.getElementById("tolerance-summary");
      const kv = h("div", { class: "kvs" }, box);
      const add = (k, v) => { h("div", {}, kv, k); h("div", {}, kv, v); };
      add("drives", String(s.n));
      add("P(interference)", `${fmt(s.p_interference, 4)}, 95 % interval [${(s.p_interference_ci95 || []).map((v) => fmt(v, 4)).join(", ")}]`);
      if (s.backlash_um) add("backlash j_min 5 / 50 / 95 % (µm)", [s.backlash_um.p5, s.backlash_um.p50, s.backlash_um.p95].map((v) => fmt(v, 3)).join(" / "));
      add("tolerances", (tol.tolerances || {}).source || "");
      const hs = histogram((tol.per_sample || {}).j_min_um || []);
      const tb = (tol.settings || {}).clear_tol_um;
      chart(document.getElementById("chart-tolerance-hist"), { id: "tolerance-hist", title: `backlash j_min of ${s.n} drives as made`, xlabel: "j_min (µm)", ylabel: "drives", xname: "j_min from", yname: "drives",
        series: [{ name: "drives per bin", x: hs.x, x2: hs.x2, y: hs.y, mode: "bars", color: "#1f77b4" }],
        band: finite(tb) ? { lo: -tb, hi: tb, label: `±ε = ±${fmt(tb, 3)} µm` } : null });
      const ic = tol.interference_curve;
      if (ic && ic.scales) chart(document.getElementById("chart-tolerance-curve"), { id: "tolerance-curve", title: "P(interference) against a scale k of every tolerance (95 % interval shaded)", xlabel: "tolerance scale k", ylabel: "P(interference)", xname: "k", yname: "P",
        series: [{ name: "P(interference)", x: ic.scales, y: ic.p_interference, ylo: ic.ci_low, yhi: ic.ci_high, markers: true }], ydomain: [-0.03, 1.03] });
    }
  }
  try { build(); } catch (err) { SW.errors.push(String(err && err.stack || err)); throw err; }
})();
