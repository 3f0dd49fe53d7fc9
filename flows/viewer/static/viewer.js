// walk2map plan viewer: reads the JSON API of `w2m serve` and draws plans as SVG. No dependencies.
// Every text from the database goes into the page through textContent or setAttribute, never as HTML.
"use strict";

(() => {
  const SVGNS = "http://www.w3.org/2000/svg";
  const M_PER_DEG = (6378137 * Math.PI) / 180; // metres per degree of latitude (spherical, local use)
  const WALK_COLOURS = ["#3867d6", "#8854d0", "#0fb9b1", "#4b6584", "#a55eea", "#2d98da"];
  const COLOURS = {
    interior: "#e8eef5", interiorEdge: "#9fb3c8", wall: "#1f2a37", door: "#e67e22",
    furniture: "#b39b7d", furnitureEdge: "#7a6650", a: "#c0392b", b: "#2c7fb8",
  };
  const state = { config: { tiles: null }, rooms: [], detail: null, plan: null, diff: null, building: null };
  const $ = (id) => document.getElementById(id);

  // ------------------------------------------------------------------ helpers
  const enc = (s) => encodeURIComponent(s).replace(/\./g, "%2E"); // "." too: no "/../" in paths
  const fmt = (v, d = 1) => (v === null || v === undefined ? "–" : Number(v).toFixed(d));
  const signed = (v, d) => (v > 0 ? "+" : v < 0 ? "−" : "±") + Math.abs(v).toFixed(d);

  async function getJSON(url) {
    const r = await fetch(url, { headers: { Accept: "application/json" } });
    let body = null;
    try { body = await r.json(); } catch (e) { body = { error: `${r.status} ${r.statusText}` }; }
    if (!r.ok) throw new Error(body.error || `${r.status} ${r.statusText}`);
    return body;
  }

  function el(tag, attrs = {}, text = null) {
    const e = document.createElement(tag);
    for (const [k, v] of Object.entries(attrs)) if (v !== null && v !== undefined) e.setAttribute(k, v);
    if (text !== null) e.textContent = String(text);
    return e;
  }

  function sv(parent, tag, attrs = {}, text = null) {
    const e = document.createElementNS(SVGNS, tag);
    for (const [k, v] of Object.entries(attrs)) if (v !== null && v !== undefined) e.setAttribute(k, String(v));
    if (text !== null) e.textContent = String(text);
    if (parent) parent.appendChild(e);
    return e;
  }

  function row(tbody, cells, attrs = {}) {
    const tr = el("tr", attrs);
    for (const c of cells) {
      if (c instanceof Node) { const td = el("td"); td.appendChild(c); tr.appendChild(td); }
      else if (c && typeof c === "object") { const td = el("td", { class: c.cls || null }, c.text); tr.appendChild(td); }
      else tr.appendChild(el("td", {}, c));
    }
    tbody.appendChild(tr);
    return tr;
  }

  function showError(message) {
    const box = $("error");
    box.textContent = message;
    box.hidden = !message;
  }

  function show(view) {
    for (const v of ["home", "room", "building"]) $(`view-${v}`).hidden = v !== view;
  }

  // confidence 0 → red, 0.5 → amber, 1 → blue (told apart by most colour-blind readers too)
  function ramp(c) {
    const stops = [[0, [192, 57, 43]], [0.5, [240, 173, 78]], [1, [44, 127, 184]]];
    const t = Math.max(0, Math.min(1, Number(c)));
    const k = t <= 0.5 ? 0 : 1;
    const [t0, c0] = stops[k], [t1, c1] = stops[k + 1];
    const u = (t - t0) / (t1 - t0);
    const rgb = c0.map((v, i) => Math.round(v + u * (c1[i] - v)));
    return `rgb(${rgb[0]}, ${rgb[1]}, ${rgb[2]})`;
  }

  // ------------------------------------------------------------------ geometry → pixels
  function eachPosition(geom, fn) {
    if (!geom) return;
    const c = geom.coordinates;
    switch (geom.type) {
      case "Point": fn(c); break;
      case "LineString": c.forEach(fn); break;
      case "Polygon": case "MultiLineString": c.forEach((r) => r.forEach(fn)); break;
      case "MultiPolygon": c.forEach((p) => p.forEach((r) => r.forEach(fn))); break;
      default: break;
    }
  }

  // A frame for drawing: WGS84 documents are projected to local metres around their centre.
  function makeFrame(docs) {
    const geo = docs.some((d) => d.properties && d.properties.crs === "EPSG:4326");
    let lo = [Infinity, Infinity], hi = [-Infinity, -Infinity];
    for (const d of docs) for (const f of d.features) eachPosition(f.geometry, (p) => {
      lo = [Math.min(lo[0], p[0]), Math.min(lo[1], p[1])];
      hi = [Math.max(hi[0], p[0]), Math.max(hi[1], p[1])];
    });
    if (!isFinite(lo[0])) { lo = [0, 0]; hi = [1, 1]; }
    if (!geo) return { geo, toM: (p) => [p[0], p[1]], lo, hi };
    const lon0 = (lo[0] + hi[0]) / 2, lat0 = (lo[1] + hi[1]) / 2;
    const kx = M_PER_DEG * Math.cos((lat0 * Math.PI) / 180);
    const toM = (p) => [(p[0] - lon0) * kx, (p[1] - lat0) * M_PER_DEG];
    const toLonLat = (m) => [lon0 + m[0] / kx, lat0 + m[1] / M_PER_DEG];
    return { geo, toM, toLonLat, lon0, lat0, lo: toM(lo), hi: toM(hi) };
  }

  // Fit the frame's box into a W x H pixel area (north / +y up); px(p) takes document coordinates.
  function makeView(frame, W, H, pad = 48) {
    const dx = Math.max(frame.hi[0] - frame.lo[0], 1), dy = Math.max(frame.hi[1] - frame.lo[1], 1);
    const s = Math.min((W - 2 * pad) / dx, (H - 2 * pad - 24) / dy);
    const ox = (W - dx * s) / 2 - frame.lo[0] * s, oy = (H - 24 + dy * s) / 2 + frame.lo[1] * s;
    const pxm = (m) => [ox + m[0] * s, oy - m[1] * s];
    return { W, H, s, pxm, px: (p) => pxm(frame.toM(p)), unpx: (q) => [(q[0] - ox) / s, (oy - q[1]) / s] };
  }

  function pathOf(geom, view) {
    const ring = (r, close) => r.map((p, i) => {
      const [x, y] = view.px(p);
      return `${i ? "L" : "M"}${x.toFixed(1)} ${y.toFixed(1)}`;
    }).join("") + (close ? "Z" : "");
    switch (geom.type) {
      case "Polygon": return geom.coordinates.map((r) => ring(r, true)).join("");
      case "MultiPolygon": return geom.coordinates.map((p) => p.map((r) => ring(r, true)).join("")).join("");
      case "LineString": return ring(geom.coordinates, false);
      case "MultiLineString": return geom.coordinates.map((r) => ring(r, false)).join("");
      default: return "";
    }
  }

  function midpoint(geom, view) {
    const c = geom.coordinates;
    const a = view.px(c[0]), b = view.px(c[c.length - 1]);
    return [(a[0] + b[0]) / 2, (a[1] + b[1]) / 2];
  }

  function centre(geom, view) {
    let n = 0, x = 0, y = 0;
    eachPosition(geom, (p) => { const q = view.px(p); x += q[0]; y += q[1]; n += 1; });
    return n ? [x / n, y / n] : [0, 0];
  }

  // ------------------------------------------------------------------ map furniture: scale, north, tiles
  function niceLength(maxM) {
    const p = Math.pow(10, Math.floor(Math.log10(maxM)));
    for (const m of [5, 2, 1]) if (m * p <= maxM) return m * p;
    return p;
  }

  function drawScaleBar(svg, view) {
    const L = niceLength(Math.min(200, view.W / 4) / view.s);
    const w = L * view.s, x0 = 20, y0 = view.H - 22;
    const g = sv(svg, "g", { class: "scale-bar", "data-length-m": L });
    sv(g, "rect", { x: x0 - 6, y: y0 - 20, width: w + 46, height: 34, rx: 4, fill: "#ffffff", "fill-opacity": 0.85 });
    sv(g, "rect", { x: x0, y: y0, width: w / 2, height: 6, fill: "#1f2a37" });
    sv(g, "rect", { x: x0 + w / 2, y: y0, width: w / 2, height: 6, fill: "#ffffff", stroke: "#1f2a37" });
    sv(g, "rect", { x: x0, y: y0, width: w, height: 6, fill: "none", stroke: "#1f2a37" });
    sv(g, "text", { x: x0, y: y0 - 5, class: "map-label" }, "0");
    sv(g, "text", { x: x0 + w, y: y0 - 5, class: "map-label", "text-anchor": "middle" }, `${L} m`);
  }

  function drawNorthArrow(svg, view) {
    const x = view.W - 36, y = 20;
    const g = sv(svg, "g", { class: "north-arrow" });
    sv(g, "circle", { cx: x, cy: y + 22, r: 19, fill: "#ffffff", "fill-opacity": 0.85, stroke: "#c8d1dc" });
    sv(g, "path", { d: `M${x} ${y + 6}L${x + 8} ${y + 32}L${x} ${y + 26}L${x - 8} ${y + 32}Z`, fill: "#1f2a37" });
    sv(g, "text", { x, y: y + 4, class: "map-label north", "text-anchor": "middle" }, "N");
  }

  function frameNote(svg, view, text) {
    sv(svg, "text", { x: view.W - 12, y: view.H - 10, class: "map-note", "text-anchor": "end" }, text);
  }

  const tileX = (lon, z) => ((lon + 180) / 360) * 2 ** z;
  const tileY = (lat, z) => {
    const r = (lat * Math.PI) / 180;
    return ((1 - Math.log(Math.tan(r) + 1 / Math.cos(r)) / Math.PI) / 2) * 2 ** z;
  };
  const tileLon = (x, z) => (x / 2 ** z) * 360 - 180;
  const tileLat = (y, z) => (180 / Math.PI) * Math.atan(Math.sinh(Math.PI - (2 * Math.PI * y) / 2 ** z));

  // XYZ tiles of the operator's --tiles URL under a georeferenced drawing (nothing without one).
  function drawBasemap(svg, frame, view) {
    const url = state.config.tiles;
    if (!url || !frame.geo) return;
    const z = Math.max(0, Math.min(19, Math.round(Math.log2(156543.03 * Math.cos((frame.lat0 * Math.PI) / 180) * view.s))));
    const nw = frame.toLonLat(view.unpx([0, 0])), se = frame.toLonLat(view.unpx([view.W, view.H]));
    const x0 = Math.floor(tileX(nw[0], z)), x1 = Math.floor(tileX(se[0], z));
    const y0 = Math.floor(tileY(nw[1], z)), y1 = Math.floor(tileY(se[1], z));
    if ((x1 - x0 + 1) * (y1 - y0 + 1) > 80) return;
    const g = sv(svg, "g", { class: "layer-basemap" });
    for (let x = x0; x <= x1; x++) for (let y = y0; y <= y1; y++) {
      const a = view.pxm(frame.toM([tileLon(x, z), tileLat(y, z)]));
      const b = view.pxm(frame.toM([tileLon(x + 1, z), tileLat(y + 1, z)]));
      const href = url.replace("{z}", z).replace("{x}", x).replace("{y}", y).replace("{s}", "abc"[(x + y) % 3]);
      sv(g, "image", { href, x: a[0], y: a[1], width: b[0] - a[0], height: b[1] - a[1], preserveAspectRatio: "none", opacity: 0.75 });
    }
    let host = url;
    try { host = new URL(url.replace(/\{[a-z]\}/g, "0")).host; } catch (e) { /* keep the template */ }
    sv(svg, "text", { x: view.W - 12, y: 14, class: "map-note", "text-anchor": "end" }, `Basemap: ${host}`);
  }

  // ------------------------------------------------------------------ drawing a plan
  function layers() {
    const on = (id) => $(id).checked;
    return {
      interior: on("layer-interior"), walls: on("layer-walls"), doors: on("layer-doors"),
      furniture: on("layer-furniture"), walks: on("layer-walks"), basemap: on("layer-basemap"),
      doorConfidence: on("layer-door-confidence"), furnitureConfidence: on("layer-furniture-confidence"),
    };
  }

  function clear(svg) {
    while (svg.firstChild) svg.removeChild(svg.firstChild);
    const W = Math.max(320, svg.clientWidth || svg.parentNode.clientWidth || 800);
    const H = Math.max(320, svg.clientHeight || 520);
    svg.setAttribute("viewBox", `0 0 ${W} ${H}`);
    return [W, H];
  }

  function featureAttrs(f, extra) {
    return {
      "data-kind": f.properties.kind, "data-feature-id": f.id,
      "data-confidence": f.properties.confidence, ...extra,
    };
  }

  // Draw plan features into an SVG group, one kind after the other (interior, furniture, walls, doors).
  function drawFeatures(g, feats, view, opt) {
    const of = (k) => feats.filter((f) => f.properties.kind === k && f.geometry);
    if (opt.interior) for (const f of of("footprint")) {
      sv(g, "path", featureAttrs(f, { class: "f-footprint", d: pathOf(f.geometry, view), fill: COLOURS.interior, "fill-opacity": opt.basemap ? 0.7 : 1, stroke: COLOURS.interiorEdge, "fill-rule": "evenodd" }));
    }
    if (opt.furniture) for (const f of of("furniture")) {
      const c = opt.furnitureConfidence ? ramp(f.properties.confidence) : COLOURS.furniture;
      const p = sv(g, "path", featureAttrs(f, { class: "f-furniture", d: pathOf(f.geometry, view), fill: c, "fill-opacity": 0.8, stroke: opt.furnitureConfidence ? "#333" : COLOURS.furnitureEdge, "stroke-width": 1 }));
      sv(p, "title", {}, `${f.id}: confidence ${fmt(f.properties.confidence, 2)}`);
      if (opt.furnitureConfidence && opt.labels) {
        const [x, y] = centre(f.geometry, view);
        sv(g, "text", { x, y: y + 4, class: "conf-label furniture-confidence-label", "text-anchor": "middle" }, fmt(f.properties.confidence, 2));
      }
    }
    if (opt.walls) for (const f of of("wall")) {
      sv(g, "path", featureAttrs(f, { class: "f-wall", d: pathOf(f.geometry, view), stroke: COLOURS.wall, "stroke-width": 3, "stroke-linecap": "square", fill: "none" }));
    }
    if (opt.doors) for (const f of of("door")) {
      const c = opt.doorConfidence ? ramp(f.properties.confidence) : COLOURS.door;
      const p = sv(g, "path", featureAttrs(f, { class: "f-door", d: pathOf(f.geometry, view), stroke: c, "stroke-width": 6, "stroke-linecap": "butt", fill: "none" }));
      sv(p, "title", {}, `${f.id}: confidence ${fmt(f.properties.confidence, 2)}`);
      if (opt.doorConfidence && opt.labels) {
        const [x, y] = midpoint(f.geometry, view);
        const t = sv(g, "g", { class: "door-confidence-label" });
        sv(t, "rect", { x: x - 17, y: y - 22, width: 34, height: 15, rx: 3, fill: "#ffffff", stroke: c });
        sv(t, "text", { x, y: y - 11, class: "conf-label", "text-anchor": "middle" }, fmt(f.properties.confidence, 2));
      }
    }
  }

  function drawPlan() {
    const svg = $("plan-svg"), doc = state.plan;
    const [W, H] = clear(svg);
    if (!doc) return;
    const opt = { ...layers(), labels: true };
    const frame = makeFrame([doc]);
    const view = makeView(frame, W, H);
    if (opt.basemap) drawBasemap(svg, frame, view);
    const g = sv(svg, "g", { class: "plan" });
    drawFeatures(g, doc.features, view, opt);
    if (opt.walks) {
      const wg = sv(svg, "g", { class: "layer-walks" });
      doc.features.filter((f) => f.properties.kind === "walk" && f.geometry).forEach((f) => {
        const colour = WALK_COLOURS[f.properties.position % WALK_COLOURS.length];
        sv(wg, "path", { class: "f-walk", "data-kind": "walk", "data-fused": "true", "data-walk-id": f.properties.walk_id, d: pathOf(f.geometry, view), stroke: colour, "stroke-width": 1.4, "stroke-opacity": 0.6, fill: "none", "stroke-linejoin": "round" });
      });
    }
    drawScaleBar(svg, view);
    if (frame.geo) {
      drawNorthArrow(svg, view);
      const hd = doc.properties.heading_deg || 0;
      frameNote(svg, view, `WGS84 (EPSG:4326), north up · room heading ${fmt(hd, 1)}°`);
    } else {
      frameNote(svg, view, "Local room frame, metres (not georeferenced: no north)");
    }
    $("confidence-legend").hidden = !(opt.doorConfidence || opt.furnitureConfidence);
  }

  function thumb(coords, colour) {
    const svg = sv(null, "svg", { class: "thumb", viewBox: "0 0 120 90", width: 120, height: 90 });
    const doc = { properties: { crs: "local" }, features: [{ geometry: { type: "LineString", coordinates: coords } }] };
    const view = makeView(makeFrame([doc]), 120, 90, 8);
    sv(svg, "path", { d: pathOf(doc.features[0].geometry, view), stroke: colour, "stroke-width": 1.2, "stroke-dasharray": "3 2", fill: "none" });
    return svg;
  }

  // ------------------------------------------------------------------ the room view
  function fillRoomNumbers(doc) {
    const p = doc.properties;
    $("stat-area").textContent = fmt(p.area_m2, 1);
    $("count-doors").textContent = p.n_doors;
    $("count-doors").setAttribute("data-count", p.n_doors);
    $("count-furniture").textContent = p.n_furniture;
    $("count-furniture").setAttribute("data-count", p.n_furniture);
    $("stat-furniture-area").textContent = `${fmt(p.furniture_area_m2, 1)} m²`;
    $("stat-confidence").textContent = fmt(p.footprint_confidence, 2);
    $("stat-mean-confidence").textContent = `mean of all features ${fmt(p.summary.mean_confidence, 2)}`;
    const walks = doc.features.filter((f) => f.properties.kind === "walk");
    $("stat-walks").textContent = `${p.n_walks_fused} / ${walks.length}`;
    $("stat-walks-sub").textContent = p.walks_not_in_version.length ? `${p.walks_not_in_version.length} newer walk(s) not in this version` : "";
    $("stat-model").textContent = p.model_version;
    $("stat-created").textContent = p.summary.created_at.replace("T", " ").slice(0, 16) + " UTC";
  }

  function fillRoomTables(doc) {
    const wt = $("walk-table").tBodies[0], dt = $("door-table").tBodies[0], ft = $("furniture-table").tBodies[0];
    for (const t of [wt, dt, ft]) t.replaceChildren();
    const apart = $("walks-apart-list");
    apart.replaceChildren();
    for (const f of doc.features.filter((x) => x.properties.kind === "walk")) {
      const w = f.properties;
      const status = w.erased ? "erased" : w.fused ? "fused" : "not fused";
      const badge = el("span", { class: `status status-${status.replace(" ", "-")}` }, status);
      row(wt, [w.position + 1, w.walk_id === null ? "–" : w.walk_id, badge, { text: fmt(w.length_m, 1), cls: "num" }, { text: fmt(w.duration_s, 0), cls: "num" }],
        { class: `walk-row walk-${w.fused ? "fused" : "not-fused"}`, "data-walk-id": w.walk_id, "data-fused": w.fused });
      if (!w.fused && w.shape_m) {
        const card = el("figure", { class: "thumb-card", "data-walk-id": w.walk_id });
        card.appendChild(thumb(w.shape_m, "#7f8c8d"));
        card.appendChild(el("figcaption", {}, `walk ${w.walk_id} · ${fmt(w.length_m, 0)} m`));
        apart.appendChild(card);
      }
    }
    $("walks-apart").hidden = apart.childElementCount === 0;
    const other = doc.properties.walks_not_in_version;
    $("walks-other").textContent = other.length ? `Walks of the room not in this version: ${other.join(", ")}` : "";
    for (const f of doc.features.filter((x) => x.properties.kind === "door")) {
      const c = f.geometry.coordinates, frame = makeFrame([doc]);
      const a = frame.toM(c[0]), b = frame.toM(c[c.length - 1]);
      row(dt, [f.id.split("/").pop(), { text: fmt(Math.hypot(b[0] - a[0], b[1] - a[1]), 2), cls: "num" }, confidenceCell(f.properties.confidence)], { class: "door-row", "data-feature-id": f.id });
    }
    for (const f of doc.features.filter((x) => x.properties.kind === "furniture")) {
      row(ft, [f.id.split("/").pop(), { text: fmt(areaM2(f.geometry, makeFrame([doc])), 2), cls: "num" }, confidenceCell(f.properties.confidence)], { class: "furniture-row", "data-feature-id": f.id });
    }
  }

  function confidenceCell(c) {
    const wrap = el("span", { class: "conf" });
    const sw = sv(null, "svg", { width: 10, height: 10, class: "conf-sw" });
    sv(sw, "rect", { width: 10, height: 10, rx: 2, fill: ramp(c) });
    wrap.appendChild(sw);
    wrap.appendChild(document.createTextNode(` ${fmt(c, 2)}`));
    return wrap;
  }

  function areaM2(geom, frame) {
    const ring = (r) => { let a = 0; const m = r.map(frame.toM); for (let i = 0; i + 1 < m.length; i++) a += m[i][0] * m[i + 1][1] - m[i + 1][0] * m[i][1]; return a / 2; };
    const poly = (p) => Math.abs(ring(p[0])) - p.slice(1).reduce((s, r) => s + Math.abs(ring(r)), 0);
    if (geom.type === "Polygon") return poly(geom.coordinates);
    if (geom.type === "MultiPolygon") return geom.coordinates.reduce((s, p) => s + poly(p), 0);
    return 0;
  }

  function fillHistory(detail) {
    const tb = $("history-table").tBodies[0];
    tb.replaceChildren();
    const vs = detail.versions, n = vs.length;
    for (const v of vs) {
      const ra = el("input", { type: "radio", name: "diff-a", value: v.version, "aria-label": `A: version ${v.version}` });
      const rb = el("input", { type: "radio", name: "diff-b", value: v.version, "aria-label": `B: version ${v.version}` });
      ra.checked = v.version === (n > 1 ? vs[n - 2].version : vs[0].version);
      rb.checked = v.version === vs[n - 1].version;
      row(tb, [ra, rb, { text: v.version, cls: "num" }, v.created_at.replace("T", " ").slice(0, 16), v.model_version,
        { text: `${v.n_walks_fused} / ${v.n_walks}`, cls: "num" }, { text: fmt(v.area_m2, 1), cls: "num" },
        { text: v.n_doors, cls: "num" }, { text: fmt(v.furniture_area_m2, 1), cls: "num" }, { text: fmt(v.mean_confidence, 2), cls: "num" }],
        { class: "version-row", "data-version": v.version });
    }
    $("compare-button").disabled = n < 2;
    $("diff-panel").hidden = true;
  }

  async function loadVersion(n) {
    const key = state.detail.room.room_key;
    state.plan = await getJSON(`/api/rooms/${enc(key)}/plan?version=${n}`);
    fillRoomNumbers(state.plan);
    fillRoomTables(state.plan);
    drawPlan();
  }

  function markActive(key) {
    for (const a of document.querySelectorAll("#tree .room-link")) {
      a.classList.toggle("active", a.getAttribute("data-room-key") === key);
    }
  }

  async function showRoom(key) {
    show("room");
    markActive(key);
    state.detail = await getJSON(`/api/rooms/${enc(key)}`);
    const r = state.detail.room;
    $("room-title").textContent = r.room_key;
    const crumbs = $("room-crumbs");
    crumbs.replaceChildren();
    if (r.building !== null) {
      crumbs.appendChild(el("span", {}, r.site));
      crumbs.appendChild(el("span", { class: "sep" }, "›"));
      crumbs.appendChild(el("a", { href: `#/building/${enc(r.site)}/${enc(r.building)}` }, r.building));
    } else crumbs.appendChild(el("span", {}, "Rooms in no building"));
    $("room-frame").textContent = r.georeferenced ? `georeferenced · ${fmt(r.anchor_lat_deg, 5)}° N, ${fmt(r.anchor_lon_deg, 5)}° E` : "local frame (metres)";
    $("room-frame").className = `badge ${r.georeferenced ? "badge-geo" : "badge-local"}`;
    $("basemap-toggle").hidden = !(state.config.tiles && r.georeferenced);
    const sel = $("version-select");
    sel.replaceChildren();
    for (const v of state.detail.versions) sel.appendChild(el("option", { value: v.version }, `v${v.version} · ${v.created_at.slice(0, 10)}`));
    fillHistory(state.detail);
    if (!state.detail.versions.length) {
      state.plan = null;
      drawPlan();
      showError(`Room ${r.room_key} has no plan yet.`);
      return;
    }
    const cur = state.detail.versions[state.detail.versions.length - 1].version;
    sel.value = String(cur);
    await loadVersion(cur);
  }

  // ------------------------------------------------------------------ comparing two versions
  const DIFF_ROWS = [
    ["area_m2", "Floor area (m²)", 1], ["n_doors", "Doors", 0], ["n_furniture", "Furniture pieces", 0],
    ["furniture_area_m2", "Furniture area (m²)", 1], ["footprint_confidence", "Footprint confidence", 2],
    ["mean_confidence", "Mean confidence", 2], ["n_walks", "Walks", 0], ["n_walks_fused", "Walks fused", 0],
  ];

  async function compare() {
    const a = document.querySelector("input[name=diff-a]:checked"), b = document.querySelector("input[name=diff-b]:checked");
    if (!a || !b) return;
    const key = state.detail.room.room_key;
    const [diff, pa, pb] = await Promise.all([
      getJSON(`/api/rooms/${enc(key)}/diff?a=${a.value}&b=${b.value}`),
      getJSON(`/api/rooms/${enc(key)}/plan?version=${a.value}`),
      getJSON(`/api/rooms/${enc(key)}/plan?version=${b.value}`),
    ]);
    state.diff = { diff, pa, pb };
    $("diff-panel").hidden = false;
    $("diff-col-a").textContent = `v${diff.a.version}`;
    $("diff-col-b").textContent = `v${diff.b.version}`;
    $("diff-legend-a").textContent = `A: version ${diff.a.version} (dashed)`;
    $("diff-legend-b").textContent = `B: version ${diff.b.version}`;
    const tb = $("diff-table").tBodies[0];
    tb.replaceChildren();
    for (const [k, label, d] of DIFF_ROWS) {
      const ch = diff.change[k];
      row(tb, [label, { text: fmt(diff.a[k], d), cls: "num" }, { text: fmt(diff.b[k], d), cls: "num" },
        { text: signed(ch, d), cls: `num delta ${ch > 0 ? "up" : ch < 0 ? "down" : "same"}` }], { "data-metric": k, "data-change": ch });
    }
    const fp = diff.footprint, dr = diff.doors;
    $("diff-footprint").textContent = `Footprint overlap (IoU) ${fmt(fp.iou, 3)}; ${fmt(fp.added_m2, 2)} m² added, ${fmt(fp.removed_m2, 2)} m² removed; centre moved ${fmt(fp.centroid_shift_m, 2)} m.`;
    $("diff-doors").textContent = `Doors: ${dr.matched.length} matched, ${dr.added.length} added, ${dr.removed.length} removed.`;
    drawDiff();
  }

  function drawDiff() {
    if (!state.diff) return;
    const svg = $("diff-svg"), { pa, pb } = state.diff;
    const [W, H] = clear(svg);
    const frame = makeFrame([pa, pb]);
    const view = makeView(frame, W, H);
    // B solid first, then A dashed over it: where the versions agree both stay visible
    for (const [doc, colour, dash, cls] of [[pb, COLOURS.b, null, "outline-b"], [pa, COLOURS.a, "7 5", "outline-a"]]) {
      const g = sv(svg, "g", { class: cls });
      for (const f of doc.features.filter((x) => x.geometry && ["footprint", "door", "furniture"].includes(x.properties.kind))) {
        const k = f.properties.kind;
        sv(g, "path", featureAttrs(f, { d: pathOf(f.geometry, view), fill: k === "footprint" ? colour : "none", "fill-opacity": k === "footprint" ? 0.06 : 0, stroke: colour, "stroke-width": k === "door" ? 6 : k === "footprint" ? 2.2 : 1, "stroke-dasharray": dash, "stroke-opacity": k === "furniture" ? 0.55 : k === "door" ? 0.7 : 1 }));
      }
    }
    drawScaleBar(svg, view);
    if (frame.geo) drawNorthArrow(svg, view);
    frameNote(svg, view, frame.geo ? "WGS84, north up" : "Local room frame, metres");
  }

  // ------------------------------------------------------------------ the building view
  async function showBuilding(site, building) {
    show("building");
    state.building = await getJSON(`/api/buildings/${enc(site)}/${enc(building)}/plans`);
    const p = state.building.properties;
    $("building-title").textContent = building;
    const crumbs = $("building-crumbs");
    crumbs.replaceChildren(el("span", {}, site), el("span", { class: "sep" }, "›"), el("span", {}, building));
    const total = p.rooms.reduce((s, r) => s + r.area_m2, 0);
    const stats = $("building-stats");
    stats.replaceChildren();
    for (const [label, value, id] of [["Rooms on the map", p.rooms.length, "building-count-placed"], ["Rooms in a local frame", p.rooms_local.length, "building-count-local"], ["Rooms without a plan", p.rooms_without_plan.length, null], ["Mapped floor area", `${fmt(total, 1)} m²`, null]]) {
      const s = el("div", { class: "stat" });
      s.appendChild(el("span", { class: "label" }, label));
      s.appendChild(el("span", { class: "value", id }, value));
      stats.appendChild(s);
    }
    const tb = $("building-rooms").tBodies[0];
    tb.replaceChildren();
    for (const r of p.rooms) {
      row(tb, [roomLink(r.room_key), { text: r.version, cls: "num" }, { text: fmt(r.area_m2, 1), cls: "num" }, { text: r.n_doors, cls: "num" }, { text: r.n_furniture, cls: "num" }, { text: fmt(r.mean_confidence, 2), cls: "num" }], { "data-room-key": r.room_key });
    }
    const local = $("building-local");
    local.replaceChildren();
    if (p.rooms_local.length) {
      local.appendChild(document.createTextNode("Rooms in a local frame (no georeference, so not on the map): "));
      p.rooms_local.forEach((k, i) => { if (i) local.appendChild(document.createTextNode(", ")); local.appendChild(roomLink(k)); });
    }
    drawBuilding();
  }

  function drawBuilding() {
    const svg = $("building-svg"), doc = state.building;
    if (!doc) return;
    const [W, H] = clear(svg);
    if (!doc.features.length) {
      sv(svg, "text", { x: W / 2, y: H / 2, "text-anchor": "middle", class: "map-note" }, "No georeferenced room of this building has a plan yet.");
      return;
    }
    const frame = makeFrame([doc]);
    const view = makeView(frame, W, H);
    drawBasemap(svg, frame, view);
    const opt = { interior: true, walls: true, doors: true, furniture: true, basemap: Boolean(state.config.tiles), labels: false };
    const byRoom = new Map();
    for (const f of doc.features) {
      if (!byRoom.has(f.properties.room_key)) byRoom.set(f.properties.room_key, []);
      byRoom.get(f.properties.room_key).push(f);
    }
    for (const [key, feats] of byRoom) {
      const a = sv(svg, "a", { href: `#/room/${enc(key)}`, class: "building-room", "data-room-key": key });
      sv(a, "title", {}, key);
      drawFeatures(a, feats, view, opt);
      const fp = feats.find((f) => f.properties.kind === "footprint");
      if (fp) {
        const [x, y] = centre(fp.geometry, view);
        sv(a, "text", { x, y, class: "room-label", "text-anchor": "middle" }, key);
      }
    }
    drawScaleBar(svg, view);
    drawNorthArrow(svg, view);
    frameNote(svg, view, "WGS84 (EPSG:4326), north up, drawn in local metres");
  }

  // ------------------------------------------------------------------ the tree, the home page, search
  function roomLink(key) {
    return el("a", { href: `#/room/${enc(key)}`, class: "room-link", "data-room-key": key }, key);
  }

  function groupRooms(rooms) {
    const sites = new Map(), loose = [];
    for (const r of rooms) {
      if (r.building === null) { loose.push(r); continue; }
      if (!sites.has(r.site)) sites.set(r.site, new Map());
      const b = sites.get(r.site);
      if (!b.has(r.building)) b.set(r.building, []);
      b.get(r.building).push(r);
    }
    return { sites, loose };
  }

  function fillTree(rooms) {
    const tree = $("tree");
    tree.replaceChildren();
    const { sites, loose } = groupRooms(rooms);
    const list = (rs) => {
      const ul = el("ul", { class: "tree-rooms" });
      for (const r of rs) {
        const li = el("li");
        li.appendChild(roomLink(r.room_key));
        li.appendChild(el("span", { class: `dot ${r.georeferenced ? "dot-geo" : "dot-local"}`, title: r.georeferenced ? "georeferenced" : "local frame" }));
        ul.appendChild(li);
      }
      return ul;
    };
    for (const [site, buildings] of sites) {
      const s = el("div", { class: "tree-site", "data-site": site });
      s.appendChild(el("div", { class: "tree-site-name" }, site));
      for (const [b, rs] of buildings) {
        const d = el("div", { class: "tree-building", "data-building": b });
        const head = el("div", { class: "tree-building-head" });
        head.appendChild(el("a", { class: "tree-building-name", href: `#/building/${enc(site)}/${enc(b)}` }, b));
        head.appendChild(el("span", { class: "count" }, rs.length));
        d.appendChild(head);
        d.appendChild(list(rs));
        s.appendChild(d);
      }
      tree.appendChild(s);
    }
    if (loose.length) {
      const s = el("div", { class: "tree-site tree-loose" });
      s.appendChild(el("div", { class: "tree-site-name" }, "Rooms in no building"));
      s.appendChild(list(loose));
      tree.appendChild(s);
    }
    if (!rooms.length) tree.appendChild(el("p", { class: "hint", id: "no-rooms" }, "No rooms match."));
    if (state.detail && !$("view-room").hidden) markActive(state.detail.room.room_key);
  }

  function fillHome(rooms, buildings) {
    const tb = $("rooms-table").tBodies[0];
    tb.replaceChildren();
    for (const r of rooms) {
      const c = r.current;
      row(tb, [roomLink(r.room_key), r.building === null ? "(no building)" : `${r.site} · ${r.building}`, r.georeferenced ? "WGS84" : "local",
        { text: c ? c.version : "–", cls: "num" }, { text: c ? fmt(c.area_m2, 1) : "–", cls: "num" }, { text: c ? c.n_doors : "–", cls: "num" },
        { text: c ? fmt(c.furniture_area_m2, 1) : "–", cls: "num" }, { text: c ? fmt(c.mean_confidence, 2) : "–", cls: "num" }]);
    }
    if (!buildings) return;
    const cards = $("home-buildings");
    cards.replaceChildren();
    for (const b of buildings.buildings) {
      const a = el("a", { class: "card", href: `#/building/${enc(b.site)}/${enc(b.building)}` });
      a.appendChild(el("span", { class: "card-site" }, b.site));
      a.appendChild(el("span", { class: "card-title" }, b.building));
      a.appendChild(el("span", { class: "card-sub" }, `${b.n_rooms} room(s), ${b.n_georeferenced} georeferenced`));
      cards.appendChild(a);
    }
    const stats = $("home-stats");
    stats.replaceChildren();
    const planned = rooms.filter((r) => r.current).length;
    for (const [label, value] of [["Buildings", buildings.buildings.length], ["Rooms", rooms.length], ["Rooms with a plan", planned], ["Rooms in no building", buildings.n_rooms_without_building]]) {
      const s = el("div", { class: "stat" });
      s.appendChild(el("span", { class: "label" }, label));
      s.appendChild(el("span", { class: "value" }, value));
      stats.appendChild(s);
    }
  }

  let searchTimer = null;
  function onSearch() {
    clearTimeout(searchTimer);
    searchTimer = setTimeout(async () => {
      const q = $("search").value.trim();
      try {
        const found = await getJSON(`/api/rooms${q ? `?q=${encodeURIComponent(q)}` : ""}`);
        fillTree(found.rooms);
        fillHome(found.rooms, null);
      } catch (e) { showError(e.message); }
    }, 200);
  }

  // ------------------------------------------------------------------ routing
  async function route() {
    showError("");
    const parts = location.hash.replace(/^#\/?/, "").split("/");
    try {
      if (parts[0] === "room" && parts.length >= 2) await showRoom(decodeURIComponent(parts[1]));
      else if (parts[0] === "building" && parts.length >= 3) await showBuilding(decodeURIComponent(parts[1]), decodeURIComponent(parts[2]));
      else show("home");
    } catch (e) { showError(e.message); }
    document.body.setAttribute("data-ready", location.hash || "#/");
  }

  async function start() {
    for (const id of ["layer-interior", "layer-walls", "layer-doors", "layer-furniture", "layer-walks", "layer-basemap", "layer-door-confidence", "layer-furniture-confidence"]) {
      $(id).addEventListener("change", drawPlan);
    }
    $("version-select").addEventListener("change", (e) => loadVersion(Number(e.target.value)).catch((x) => showError(x.message)));
    $("compare-button").addEventListener("click", () => compare().catch((x) => showError(x.message)));
    $("search").addEventListener("input", onSearch);
    window.addEventListener("hashchange", route);
    let resizeTimer = null;
    window.addEventListener("resize", () => { clearTimeout(resizeTimer); resizeTimer = setTimeout(() => { drawPlan(); drawDiff(); drawBuilding(); }, 150); });
    try {
      const [config, rooms, buildings] = await Promise.all([getJSON("/api/config"), getJSON("/api/rooms"), getJSON("/api/buildings")]);
      state.config = config;
      state.rooms = rooms.rooms;
      fillTree(state.rooms);
      fillHome(state.rooms, buildings);
    } catch (e) { showError(e.message); }
    await route();
  }

  document.addEventListener("DOMContentLoaded", start);
})();
