// mocapseg report page: plays the take (three.js), draws the timeline and the plots from the JSON the
// writer inlined (src/write/report.rs), and keeps one cursor for all of them.
// DOM contract: .seg / .episode / .activity / .contact boxes with data-body, data-start, data-end (0-based frames,
// half-open); window.mocapseg = {annotation, seek(frame), frame(), data, select(body), camera()}.
(function () {
  "use strict";
  const D = JSON.parse(document.getElementById("mocapseg-data").textContent);
  // a rate as a person writes it (as `inspect` prints it): the fewest decimals that keep it within 1e-7
  const rateText = (hz) => {
    for (let d = 0; d <= 9; d++) if (Math.abs(+hz.toFixed(d) - hz) <= Math.abs(hz) * 1e-7) return hz.toFixed(d);
    return String(hz);
  };
  const A = D.annotation;
  const N = Math.max(1, A.frames);
  const RATE = A.frame_rate > 0 ? A.frame_rate : 1;
  const PALETTE = ["#4e79a7", "#f28e2b", "#e15759", "#76b7b2", "#59a14f", "#edc948", "#b07aa1", "#ff9da7", "#9c755f", "#bab0ac"];
  const colour = (sym, i) => (sym === undefined || sym === null ? (i % 2 ? "#c4c8cc" : "#9aa0a6") : PALETTE[sym % PALETTE.length]);
  const WB = A.whole_body || null;
  const linf = A.settings.solver === "max-error-linf";
  let current = 0, pos = 0, playing = false, speed = 1, selected = 0;

  const el = (tag, attrs, parent, text) => {
    const e = document.createElement(tag);
    for (const k in attrs || {}) e.setAttribute(k, attrs[k]);
    if (text !== undefined) e.textContent = text;
    if (parent) parent.appendChild(e);
    return e;
  };
  const fmt = (v, d) => (v === null || v === undefined || !isFinite(v) ? "–" : Number(v).toFixed(d));
  const sci = (v) => (v === null || v === undefined || !isFinite(v) ? "–" : Number(v).toExponential(2));
  const secs = (f) => f / RATE;

  // ---- layout
  const body = document.body;
  const header = el("header", {}, body);
  el("h1", {}, header, D.take.name);
  el("span", { class: "meta" }, header,
    `${D.take.format.toUpperCase()} · ${A.frames} frames @ ${rateText(RATE)} Hz (${fmt(A.frames / RATE, 2)} s) · ${A.bodies.length} bodies · model ${A.settings.model}, solver ${A.settings.solver}` +
    (A.settings.bound !== undefined ? ` ${A.settings.bound}` : "") + (A.settings.segments !== undefined ? ` K=${A.settings.segments}` : ""));
  const top = el("div", { id: "top" }, body);
  const view = el("div", { id: "view" }, top);
  el("div", { class: "hint" }, view, "drag: orbit · wheel: zoom · right-drag: pan");
  const side = el("div", { id: "side" }, top);
  const kPanel = el("div", { class: "panel", id: "errk" }, side);
  const kTitle = el("h2", {}, kPanel, "Error–K curve");
  const kCanvas = el("canvas", { height: "170" }, kPanel);
  const kNote = el("div", { class: "note" }, kPanel);
  const gPanel = el("div", { class: "panel", id: "gaps" }, side);
  const gTitle = el("h2", {}, gPanel, "Gaps per marker");
  const gCanvas = el("canvas", { height: "150" }, gPanel);
  const gNote = el("div", { class: "note" }, gPanel);

  const controls = el("div", { id: "controls" }, body);
  const playBtn = el("button", { id: "play", type: "button" }, controls, "Play");
  const speedSel = el("select", { id: "speed", title: "playback speed" }, controls);
  for (const s of [0.1, 0.25, 0.5, 1, 2, 4]) {
    const o = el("option", { value: String(s) }, speedSel, `${s}×`);
    if (s === 1) o.selected = true;
  }
  const scrub = el("input", { id: "scrub", type: "range", min: "0", max: String(N - 1), step: "1", value: "0" }, controls);
  const followLabel = el("label", { class: "follow", title: "keep the subject in view as it moves" }, controls);
  const followBox = el("input", { id: "follow", type: "checkbox" }, followLabel);
  followBox.checked = true;
  followLabel.appendChild(document.createTextNode(" follow"));
  const frameBtn = el("button", { id: "frame", type: "button", title: "put the camera back on the subject" }, controls, "Frame");
  const clock = el("span", { class: "clock" }, controls);

  // Warnings of one kind fold into one line, with their count; the bodies (or the messages) on demand.
  if ((A.warnings || []).length) {
    const w = el("div", { id: "warnings" }, body);
    const kinds = new Map();
    for (const x of A.warnings) {
      if (!kinds.has(x.kind)) kinds.set(x.kind, []);
      kinds.get(x.kind).push(x);
    }
    for (const [kind, list] of kinds) {
      if (list.length === 1) { el("div", { class: "warning", "data-kind": kind }, w, `warning: ${list[0].message}`); continue; }
      // "body X: not segmented: …" without its body, when that leaves the same words for all
      const rest = list.map((x) => (x.body && x.message.startsWith(`body ${x.body}: `) ? x.message.slice(x.body.length + 7) : null));
      const same = rest.every((r) => r !== null && r === rest[0]);
      const d = el("details", { class: "warning", "data-kind": kind, "data-count": String(list.length) }, w);
      el("summary", {}, d, same ? `warning: ${list.length} bodies ${rest[0]}` : `warning: ${list.length} × ${kind}: ${list[0].message} …`);
      if (same) el("div", { class: "names" }, d, list.map((x) => x.body).join(", "));
      else for (const x of list) el("div", { class: "names" }, d, x.message);
    }
  }

  // ---- timeline
  const tl = el("div", { id: "timeline" }, body);
  const tip = el("div", { id: "tip" }, body);
  const boxesByBody = []; // per body: its segment boxes in order
  const topBoxes = []; // [boxes, intervals] of the whole-body rows, for highlighting
  const row = (name, cls) => {
    const r = el("div", { class: "trow " + (cls || "") }, tl);
    el("div", { class: "name", title: name }, r, name);
    return el("div", { class: "track" }, r);
  };
  const place = (e, s, t) => {
    e.style.left = (100 * s / N) + "%";
    e.style.width = Math.max(0, 100 * (t - s) / N) + "%";
  };
  const box = (track, cls, bodyName, s, t, fill, text) => {
    const b = el("div", { class: cls, "data-body": bodyName, "data-start": String(s), "data-end": String(t) }, track);
    place(b, s, t);
    b.style.background = fill;
    b.dataset.tip = text;
    return b;
  };
  const span = (s, t) => `frames [${s}, ${t}) · ${fmt(secs(s), 3)}–${fmt(secs(t), 3)} s`;
  if ((D.events || []).length) {
    const tr = row("events");
    for (const ev of D.events) {
      const f = Math.min(Math.max(ev.frame, 0), N);
      const m = el("div", { class: "event", "data-frame": String(f) }, tr);
      m.style.left = (100 * f / N) + "%";
      m.dataset.tip = `${ev.context} ${ev.label}\nt = ${fmt(ev.time, 3)} s (frame ${fmt(f, 1)})`;
      el("span", {}, m, ev.label.slice(0, 14));
    }
  }
  if (WB && (WB.activities || []).length) {
    const tr = row("activities");
    const boxes = WB.activities.map((a, i) =>
      box(tr, "activity", "whole body", a.start, a.end, colour(a.id, i), `activity ${a.id}: ${a.label}\n${span(a.start, a.end)}\nepisodes ${(a.episodes || []).join(", ")}`));
    topBoxes.push([boxes, WB.activities]);
  }
  if (WB && (WB.episodes || []).length) {
    const tr = row("episodes (whole body)");
    const boxes = WB.episodes.map((e, i) =>
      box(tr, "episode", "whole body", e.start, e.end, colour(e.id, i), `episode ${e.id}: ${e.label}\n${span(e.start, e.end)}`));
    topBoxes.push([boxes, WB.episodes]);
  }
  const bodyRows = [];
  A.bodies.forEach((b, bi) => {
    const tr = row(b.name, "body");
    bodyRows.push(tr.parentNode);
    tr.parentNode.addEventListener("mouseenter", () => select(bi));
    boxesByBody.push(b.segments.map((g, i) =>
      box(tr, "seg", b.name, g.start, g.end, colour(g.symbol, i),
        `${b.name} · segment ${i + 1}/${b.segments.length}\n${g.label ? "primitive " + g.symbol + ": " + g.label + "\n" : ""}${span(g.start, g.end)}\nerror ${sci(g.error)} m² (sum) · L∞ ${fmt(1000 * g.error_linf, 2)} mm`)));
    for (const [i, e] of (b.episodes || []).entries())
      box(tr, "episode", b.name, e.start, e.end, colour(e.id, i), `${b.name} episode ${e.id}: ${e.label}\n${span(e.start, e.end)}`);
    for (const [i, c] of (b.contacts || []).entries())
      box(tr, "contact", b.name, c.start, c.end, "#202124", `${b.name} on the floor (contact ${i + 1}/${b.contacts.length})\n${span(c.start, c.end)}`);
  });
  const axis = el("div", { id: "axis" }, tl);
  const cursor = el("div", { id: "cursor" }, tl);
  const errPanel = el("div", { class: "panel", id: "errtime" }, el("div", { id: "plots" }, body));
  el("h2", {}, errPanel, "Approximation error over time");
  const eCanvas = el("canvas", { height: "150" }, errPanel);
  el("div", { class: "note" }, errPanel,
    "Per body, each segment's L∞ error (the largest marker's root of summed squared error on the segment, mm) as a step function over its frames" +
    (linf ? `; dashed: the bound D = ${fmt(1000 * A.settings.bound, 1)} mm.` : ".") + " The body under the mouse in the timeline is drawn in colour." +
    (A.bodies.some((b) => b.keys) ? " Green ticks: the frames where the sparse keys of --key-error keep a key on the body's channels." : ""));
  const eKeys = el("div", { class: "note", id: "keys" }, errPanel);

  const niceStep = (raw) => {
    const p = Math.pow(10, Math.floor(Math.log10(raw)));
    for (const m of [1, 2, 5, 10]) if (m * p >= raw) return m * p;
    return 10 * p;
  };
  const dur = N / RATE;
  const tick = niceStep(Math.max(dur / 12, 1e-6));
  for (let t = 0; t <= dur + 1e-9; t += tick) {
    const x = (100 * t * RATE / N) + "%";
    el("div", { class: "tick" }, axis).style.left = x;
    el("div", { class: "lab" }, axis, `${+t.toFixed(3)} s`).style.left = x;
    el("div", { class: "lab frames" }, axis, `${Math.round(t * RATE)}`).style.left = x;
  }

  // tooltips, clicks, scrubbing
  tl.addEventListener("mousemove", (ev) => {
    const t = ev.target.closest("[data-tip]");
    if (!t) { tip.style.display = "none"; return; }
    tip.textContent = t.dataset.tip;
    tip.style.display = "block";
    tip.style.left = Math.min(ev.clientX + 12, window.innerWidth - 430) + "px";
    tip.style.top = (ev.clientY + 14) + "px";
  });
  tl.addEventListener("mouseleave", () => { tip.style.display = "none"; });
  const frameAt = (track, clientX) => {
    const r = track.getBoundingClientRect();
    return Math.round(Math.min(Math.max((clientX - r.left) / r.width, 0), 1) * (N - 1));
  };
  let dragging = null;
  tl.addEventListener("mousedown", (ev) => {
    const b = ev.target.closest(".seg, .episode, .activity");
    const track = ev.target.closest(".track");
    if (!track) return;
    ev.preventDefault();
    if (b) {
      const bi = A.bodies.findIndex((x) => x.name === b.dataset.body);
      if (bi >= 0) select(bi);
      seek(+b.dataset.start);
      return;
    }
    dragging = track;
    seek(frameAt(track, ev.clientX));
  });
  window.addEventListener("mousemove", (ev) => { if (dragging) seek(frameAt(dragging, ev.clientX)); });
  window.addEventListener("mouseup", () => { dragging = null; });

  // ---- 3-D view
  const P = D.pose;
  const npts = P.names.length;
  const raw = Uint8Array.from(atob(P.data), (c) => c.charCodeAt(0));
  const q = new DataView(raw.buffer);
  const MISSING = -32768;
  const coord = (pf, i, c) => {
    const v = q.getInt16(((pf * npts + i) * 3 + c) * 2, true);
    return v === MISSING ? NaN : P.centre[c] + v * P.scale;
  };
  // The subject: per pose frame, the box of its seen points; its size, the 90th percentile of the
  // boxes' largest side (a stray point in a few frames does not shrink the view); and a track of the
  // boxes' centres, smoothed over about a second, that the camera follows.
  const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
  const boxCentre = [], sides = [];
  for (let pf = 0; pf < P.frames; pf++) {
    const l = [Infinity, Infinity, Infinity], h = [-Infinity, -Infinity, -Infinity];
    for (let i = 0; i < npts; i++) for (let c = 0; c < 3; c++) {
      const v = coord(pf, i, c);
      if (v < l[c]) l[c] = v;
      if (v > h[c]) h[c] = v;
    }
    for (let c = 0; c < 3; c++) { lo[c] = Math.min(lo[c], l[c]); hi[c] = Math.max(hi[c], h[c]); }
    if (isFinite(l[0])) { boxCentre.push([(l[0] + h[0]) / 2, (l[1] + h[1]) / 2, (l[2] + h[2]) / 2]); sides.push(Math.max(h[0] - l[0], h[1] - l[1], h[2] - l[2])); }
    else boxCentre.push(null);
  }
  sides.sort((a, b) => a - b);
  const subjectSize = Math.max(sides.length ? sides[Math.min(sides.length - 1, Math.floor(sides.length * 0.9))] : 0, 0.2);
  const half = Math.max(1, Math.round(0.5 * RATE / P.step)); // pose frames in half a second
  const track = boxCentre.map((_, pf) => {
    const m = [0, 0, 0];
    let n = 0;
    for (let j = Math.max(0, pf - half); j <= Math.min(P.frames - 1, pf + half); j++) {
      const b = boxCentre[j];
      if (b) { m[0] += b[0]; m[1] += b[1]; m[2] += b[2]; n++; }
    }
    return n ? m.map((v) => v / n) : null;
  });
  // a frame without any seen point keeps the last centre (or the next one, at the start)
  for (let pf = 1; pf < track.length; pf++) if (!track[pf]) track[pf] = track[pf - 1];
  for (let pf = track.length - 2; pf >= 0; pf--) if (!track[pf]) track[pf] = track[pf + 1];
  // The sphere round the track's centre that holds the subject's seen points in 98% of the frames: a
  // camera that sees this sphere sees the subject from any side, as it follows the (smoothed) centre.
  const reach = [];
  for (let pf = 0; pf < P.frames; pf++) {
    const c = track[pf];
    if (!c) continue;
    let r = 0;
    for (let i = 0; i < npts; i++) {
      const d = Math.hypot(coord(pf, i, 0) - c[0], coord(pf, i, 1) - c[1], coord(pf, i, 2) - c[2]);
      if (d > r) r = d;
    }
    reach.push(r);
  }
  reach.sort((a, b) => a - b);
  const subjectRadius = Math.max(reach.length ? reach[Math.min(reach.length - 1, Math.floor(reach.length * 0.98))] : 0, subjectSize / 2, 0.1);
  let renderer = null, scene, camera, orbit, pointsGeo, linesGeo, framed = false;
  const bodyOfPoint = new Int32Array(npts).fill(-1), bodyOfEdge = new Int32Array(P.edges.length).fill(-1);
  P.body_points.forEach((pts, bi) => pts.forEach((i) => { bodyOfPoint[i] = bi; }));
  P.body_edges.forEach((es, bi) => es.forEach((i) => { bodyOfEdge[i] = bi; }));
  try {
    renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  } catch (e) {
    el("div", { class: "hint" }, view, "WebGL is not available: " + e.message).style.top = "8px";
  }
  if (renderer && npts > 0 && isFinite(lo[0])) {
    view.appendChild(renderer.domElement);
    renderer.setPixelRatio(window.devicePixelRatio || 1);
    scene = new THREE.Scene();
    scene.background = new THREE.Color(0x11181d);
    const floor = Math.min(0, lo[1]);
    const gridSize = Math.ceil(Math.max(hi[0] - lo[0], hi[2] - lo[2], 2) + 2);
    const grid = new THREE.GridHelper(gridSize, gridSize * 2, 0x546e7a, 0x2c3e46);
    grid.position.set(Math.round((lo[0] + hi[0]) / 2), floor, Math.round((lo[2] + hi[2]) / 2));
    scene.add(grid);
    camera = new THREE.PerspectiveCamera(45, 1, 0.01, 1000);
    orbit = new THREE.OrbitControls(camera, renderer.domElement);
    pointsGeo = new THREE.BufferGeometry();
    pointsGeo.setAttribute("position", new THREE.BufferAttribute(new Float32Array(npts * 3), 3).setUsage(THREE.DynamicDrawUsage));
    pointsGeo.setAttribute("color", new THREE.BufferAttribute(new Float32Array(npts * 4), 4).setUsage(THREE.DynamicDrawUsage));
    scene.add(new THREE.Points(pointsGeo, new THREE.PointsMaterial({ size: P.kind === "markers" ? 7 : 5, sizeAttenuation: false, vertexColors: true, transparent: true })));
    if (P.edges.length) {
      linesGeo = new THREE.BufferGeometry();
      linesGeo.setAttribute("position", new THREE.BufferAttribute(new Float32Array(P.edges.length * 6), 3).setUsage(THREE.DynamicDrawUsage));
      linesGeo.setAttribute("color", new THREE.BufferAttribute(new Float32Array(P.edges.length * 8), 4).setUsage(THREE.DynamicDrawUsage));
      scene.add(new THREE.LineSegments(linesGeo, new THREE.LineBasicMaterial({ vertexColors: true, transparent: true })));
    }
  } else if (!renderer) {
    renderer = null;
  }
  const rgb = (hex) => [parseInt(hex.slice(1, 3), 16) / 255, parseInt(hex.slice(3, 5), 16) / 255, parseInt(hex.slice(5, 7), 16) / 255];
  const PAL_RGB = PALETTE.map(rgb);
  const currentSeg = new Int32Array(A.bodies.length).fill(-1);
  const bodyRGB = (bi) => {
    const k = currentSeg[bi];
    if (k < 0) return [0.8, 0.8, 0.8];
    const g = A.bodies[bi].segments[k];
    return g.symbol === undefined || g.symbol === null ? (k % 2 ? [0.77, 0.78, 0.8] : [0.6, 0.63, 0.65]) : PAL_RGB[g.symbol % PAL_RGB.length];
  };
  // The camera on the subject at the current frame, from the front-right and above, as near as fits its
  // size (a sphere round its box) in the narrower of the view's two angles.
  function frameSubject() {
    if (!camera) return;
    const pf = Math.min(Math.floor(current / P.step), P.frames - 1);
    const c = track[pf] || [(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2];
    const w = view.clientWidth || 1, h = view.clientHeight || 1;
    const vfov = camera.fov * Math.PI / 180, hfov = 2 * Math.atan(Math.tan(vfov / 2) * w / h);
    const dist = 1.05 * subjectRadius / Math.sin(Math.min(vfov, hfov) / 2);
    const dir = new THREE.Vector3(0.9, 0.5, 1.3).normalize();
    orbit.target.set(c[0], c[1], c[2]);
    camera.position.set(c[0] + dir.x * dist, c[1] + dir.y * dist, c[2] + dir.z * dist);
    camera.near = Math.max(dist / 1000, 0.001);
    camera.far = dist * 100 + 4 * Math.max(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2], 1);
    camera.updateProjectionMatrix();
    orbit.update();
  }
  // Follow: the camera and its target move with the subject's smoothed centre; orbiting and zooming
  // stay the user's.
  function follow() {
    if (!camera || !followBox.checked) return;
    const pf = Math.min(Math.floor(current / P.step), P.frames - 1);
    const c = track[pf];
    if (!c) return;
    const d = new THREE.Vector3(c[0], c[1], c[2]).sub(orbit.target);
    orbit.target.add(d);
    camera.position.add(d);
    orbit.update();
  }
  function drawPose() {
    if (!scene) return;
    follow();
    const pf = Math.min(Math.floor(current / P.step), P.frames - 1);
    const pp = pointsGeo.attributes.position.array, pc = pointsGeo.attributes.color.array;
    const at = (i) => [coord(pf, i, 0), coord(pf, i, 1), coord(pf, i, 2)];
    for (let i = 0; i < npts; i++) {
      const p = at(i), ok = isFinite(p[0]);
      pp.set(ok ? p : [0, 0, 0], i * 3);
      const c = bodyOfPoint[i] >= 0 ? bodyRGB(bodyOfPoint[i]) : [0.85, 0.87, 0.9];
      pc.set([c[0], c[1], c[2], ok ? 1 : 0], i * 4);
    }
    pointsGeo.attributes.position.needsUpdate = true;
    pointsGeo.attributes.color.needsUpdate = true;
    if (linesGeo) {
      const lp = linesGeo.attributes.position.array, lc = linesGeo.attributes.color.array;
      P.edges.forEach(([a, b], e) => {
        const pa = at(a), pb = at(b), ok = isFinite(pa[0]) && isFinite(pb[0]);
        lp.set(ok ? pa : [0, 0, 0], e * 6);
        lp.set(ok ? pb : [0, 0, 0], e * 6 + 3);
        const c = bodyOfEdge[e] >= 0 ? bodyRGB(bodyOfEdge[e]) : [0.55, 0.6, 0.63];
        const al = ok ? 1 : 0;
        lc.set([c[0], c[1], c[2], al, c[0], c[1], c[2], al], e * 8);
      });
      linesGeo.attributes.position.needsUpdate = true;
      linesGeo.attributes.color.needsUpdate = true;
    }
    pointsGeo.computeBoundingSphere();
  }
  function resize() {
    if (scene) {
      const w = view.clientWidth, h = view.clientHeight;
      renderer.setSize(w, h, false);
      camera.aspect = w / Math.max(h, 1);
      camera.updateProjectionMatrix();
      if (!framed) { frameSubject(); framed = true; }
    }
    drawPlots();
  }

  // ---- plots
  const fit = (cv) => {
    const dpr = window.devicePixelRatio || 1;
    const w = cv.clientWidth || 300, h = +cv.getAttribute("height");
    if (cv.width !== Math.round(w * dpr)) { cv.width = Math.round(w * dpr); cv.style.height = h + "px"; }
    const g = cv.getContext("2d");
    g.setTransform(cv.width / w, 0, 0, cv.width / w, 0, 0);
    g.clearRect(0, 0, w, h);
    g.font = "10px system-ui, sans-serif";
    return [g, w, h];
  };
  // Runs of K (1-based) where the curve's entries are exact, and the ones that are an upper bound.
  const exactRuns = (c) => {
    const ex = c.exact && c.exact.length === c.opt.length ? c.exact : c.opt.map(() => c.stride === 1);
    const runs = [];
    ex.forEach((e, i) => {
      const last = runs[runs.length - 1];
      if (last && last.exact === !!e) last.to = i + 1; else runs.push({ exact: !!e, from: i + 1, to: i + 1 });
    });
    return runs;
  };
  function drawErrorK() {
    const b = A.bodies[selected];
    const c = (D.curves || [])[selected];
    kTitle.textContent = `Error–K curve: ${b ? b.name : "–"}`;
    const [g, w, h] = fit(kCanvas);
    if (!b || !c) { kNote.textContent = "No curve for this body."; kPanel.dataset.curve = "none"; return; }
    const K = b.segments.length;
    const chosenSum = b.segments.reduce((s, x) => s + x.error, 0);
    const runs = exactRuns(c);
    const exactAt = (k) => runs.some((r) => r.exact && k >= r.from && k <= r.to);
    const pts = c.opt.map((v, i) => ({ k: i + 1, v, exact: exactAt(i + 1) })).filter((p) => p.v !== null);
    const pos = pts.map((p) => p.v).concat([chosenSum]).filter((v) => v > 0);
    const l = 34, r = 8, t = 8, bt = 20;
    const kmax = c.opt.length;
    const X = (k) => l + (w - l - r) * (kmax > 1 ? (k - 1) / (kmax - 1) : 0.5);
    const vmin = pos.length ? Math.min(...pos) : 1e-6, vmax = pos.length ? Math.max(...pos) : 1;
    const lmin = Math.floor(Math.log10(vmin)), lmax = Math.max(Math.ceil(Math.log10(vmax)), lmin + 1);
    const Y = (v) => t + (h - t - bt) * (1 - (Math.log10(Math.max(v, Math.pow(10, lmin))) - lmin) / (lmax - lmin));
    g.strokeStyle = "#e0e0e0"; g.fillStyle = "#5f6368";
    const every = Math.max(1, Math.ceil((lmax - lmin) / 6));
    for (let e = lmin; e <= lmax; e += every) {
      g.beginPath(); g.moveTo(l, Y(Math.pow(10, e))); g.lineTo(w - r, Y(Math.pow(10, e))); g.stroke();
      g.fillText(`1e${e}`, 2, Y(Math.pow(10, e)) + 3);
    }
    const kt = Math.max(1, Math.round(kmax / 8));
    for (let k = 1; k <= kmax; k += kt) if (X(k) < w - r - 24) g.fillText(String(k), X(k) - 3, h - 6);
    g.fillText("K", w - r - 6, h - 6);
    g.strokeStyle = "#c62828"; g.setLineDash([4, 3]);
    g.beginPath(); g.moveTo(X(K), t); g.lineTo(X(K), h - bt); g.stroke(); g.setLineDash([]);
    // An upper bound: a dashed line with a band under it, down to the plot's floor (the exact OPT(K) is
    // somewhere in the band); the exact OPT(K): a solid line with dots.
    const segs = [];
    for (let i = 1; i < pts.length; i++) if (pts[i].k === pts[i - 1].k + 1) segs.push([pts[i - 1], pts[i], pts[i - 1].exact && pts[i].exact]);
    g.fillStyle = "rgba(21,101,192,0.10)";
    for (const [p0, p1, ex] of segs) if (!ex) {
      g.beginPath(); g.moveTo(X(p0.k), Y(p0.v)); g.lineTo(X(p1.k), Y(p1.v)); g.lineTo(X(p1.k), h - bt); g.lineTo(X(p0.k), h - bt); g.fill();
    }
    g.lineWidth = 1.2;
    for (const [p0, p1, ex] of segs) {
      g.strokeStyle = ex ? "#1565c0" : "#5c8fd6"; g.setLineDash(ex ? [] : [3, 2]);
      g.beginPath(); g.moveTo(X(p0.k), Y(p0.v)); g.lineTo(X(p1.k), Y(p1.v)); g.stroke();
    }
    g.setLineDash([]); g.lineWidth = 1;
    g.fillStyle = "#1565c0";
    for (const p of pts) if (p.exact) { g.beginPath(); g.arc(X(p.k), Y(p.v), 1.8, 0, 7); g.fill(); }
    g.fillStyle = "#c62828"; g.beginPath(); g.arc(X(K), Y(chosenSum), 3.5, 0, 7); g.fill();
    const optK = c.opt[K - 1];
    const span = (rs) => rs.map((x) => (x.from === x.to ? `${x.from}` : `${x.from}–${x.to}`)).join(", ");
    const ex = runs.filter((x) => x.exact), ub = runs.filter((x) => !x.exact);
    kPanel.dataset.curve = ub.length === 0 ? "exact" : ex.length === 0 ? "upper-bound" : "mixed";
    const bound = `an upper bound on OPT(K): the least error of the K-segmentations whose key frames are every ${c.stride} frames or the ` +
      `chosen segmentation's own; the exact OPT(K) is on or below it, in the shaded band (the exact pass over every frame costs too much ` +
      `${ex.length ? "there" : "on this take"})`;
    const what = ub.length === 0 ? " (exact)" :
      ex.length ? `. Solid, K = ${span(ex)}: the exact OPT(K). Dashed, K = ${span(ub)}: ${bound}` : `. Dashed: ${bound}`;
    const atK = optK === null || optK === undefined ? "" : exactAt(K) ? `; OPT(${K}) = ${sci(optK)}` : `; OPT(${K}) ≤ ${sci(optK)}`;
    kNote.textContent = `OPT(K): the least sum of squared errors (m², log scale) with exactly K segments, K = 1…${kmax}${what}. ` +
      `Red: the chosen K = ${K} (solver ${A.settings.solver}) and its segments' summed error ${sci(chosenSum)}${atK}; ` +
      "no K-segmentation is below OPT(K), so the red dot is on or above the true curve.";
  }
  const gaps = D.gaps;
  function drawGaps() {
    // Nothing to draw: say so in the panel's place, never an empty plot.
    const none = !gaps ? (P.kind === "skeleton"
      ? "No gaps: a skeleton take has none. Its joints are computed from the channels on every frame, so none is ever missing."
      : "No gaps: this take has no markers.")
      : !gaps.missing.some((m) => m > 0) ? `No gaps: all ${gaps.labels.length} markers are seen on every frame.` : null;
    if (none !== null) {
      gPanel.classList.add("empty");
      gTitle.textContent = "Gaps";
      gNote.textContent = none;
      return;
    }
    const [g, w, h] = fit(gCanvas);
    const M = gaps.labels.length;
    const with_ = gaps.missing.filter((m) => m > 0).length;
    const rh = Math.max(1, Math.min(8, (h - 4) / Math.max(M, 1)));
    const X = (f) => (w * f) / N;
    for (let k = 0; k < M; k++) {
      g.fillStyle = k % 2 ? "#eceff1" : "#f5f7f8"; g.fillRect(0, 2 + k * rh, w, rh);
      g.fillStyle = "#d32f2f";
      for (const [s, e] of gaps.intervals[k]) g.fillRect(X(s), 2 + k * rh, Math.max(X(e) - X(s), 0.7), rh);
    }
    g.fillStyle = "#d50000"; g.fillRect(X(current) - 0.5, 0, 1.5, h);
    const worst = gaps.missing.map((m, k) => [m, gaps.labels[k]]).sort((a, b) => b[0] - a[0]).slice(0, 3).filter((x) => x[0] > 0);
    gNote.textContent = `${M} markers (rows, top to bottom in file order), ${with_} with gaps (red, over the take's frames). ` +
      (worst.length ? "Most missing: " + worst.map((x) => `${x[1]} ${x[0]} frames`).join(", ") + "." : "");
  }
  function drawErrorTime() {
    const [g, w, h] = fit(eCanvas);
    const l = 170, r = 10, t = 6, bt = 14;
    const X = (f) => l + (w - l - r) * f / N;
    let vmax = linf ? A.settings.bound : 0;
    for (const b of A.bodies) for (const s of b.segments) if (isFinite(s.error_linf)) vmax = Math.max(vmax, s.error_linf);
    vmax = vmax > 0 ? vmax * 1.08 : 1;
    const Y = (v) => t + (h - t - bt) * (1 - v / vmax);
    g.fillStyle = "#5f6368";
    const st = niceStep(vmax * 1000 / 4);
    g.strokeStyle = "#eeeeee";
    for (let v = 0; v <= vmax * 1000; v += st) {
      g.beginPath(); g.moveTo(l, Y(v / 1000)); g.lineTo(w - r, Y(v / 1000)); g.stroke();
      g.fillText(`${+v.toFixed(2)} mm`, l - 44, Y(v / 1000) + 3);
    }
    const line = (b, style, width) => {
      g.strokeStyle = style; g.lineWidth = width; g.beginPath();
      b.segments.forEach((s, i) => {
        const v = isFinite(s.error_linf) ? s.error_linf : 0;
        if (i === 0) g.moveTo(X(s.start), Y(v)); else g.lineTo(X(s.start), Y(v));
        g.lineTo(X(s.end), Y(v));
      });
      g.stroke();
    };
    A.bodies.forEach((b, bi) => { if (bi !== selected) line(b, "rgba(120,144,156,0.35)", 1); });
    if (A.bodies[selected]) line(A.bodies[selected], "#1565c0", 2);
    g.lineWidth = 1;
    if (linf) {
      g.strokeStyle = "#c62828"; g.setLineDash([5, 4]);
      g.beginPath(); g.moveTo(l, Y(A.settings.bound)); g.lineTo(w - r, Y(A.settings.bound)); g.stroke(); g.setLineDash([]);
    }
    g.fillStyle = "#1565c0";
    if (A.bodies[selected]) g.fillText(A.bodies[selected].name, l + 4, t + 9);
    // the selected body's sparse keys (segment/report --key-error): a tick at each kept frame
    const k = A.bodies[selected] && A.bodies[selected].keys;
    if (k) {
      g.fillStyle = "#2e7d32";
      for (const f of k.frames) g.fillRect(X(f) - 0.5, h - bt - 6, 1, 6);
      eKeys.textContent = `${A.bodies[selected].name}: ${k.keys} keys at ${k.frames.length} of ${N} frames, ` +
        `worst ${fmt(1000 * k.error, 3)} mm within --key-error ${fmt(1000 * k.bound, 3)} mm.`;
      eCanvas.dataset.keys = String(k.frames.length);
    } else {
      eKeys.textContent = "";
      delete eCanvas.dataset.keys;
    }
    g.fillStyle = "#d50000"; g.fillRect(X(current) - 0.5, 0, 1.5, h);
  }
  function drawPlots() { drawErrorK(); drawGaps(); drawErrorTime(); }

  // ---- the one cursor
  const find = (list, f) => { // index of the interval [start, end) holding f, by binary search; -1 if none
    let a = 0, b = list.length - 1;
    while (a <= b) {
      const m = (a + b) >> 1;
      if (f < list[m].start) b = m - 1; else if (f >= list[m].end) a = m + 1; else return m;
    }
    return -1;
  };
  const topCurrent = topBoxes.map(() => -1);
  function select(bi) {
    if (bi === selected || bi < 0 || bi >= A.bodies.length) return;
    if (bodyRows[selected]) bodyRows[selected].classList.remove("selected");
    selected = bi;
    bodyRows[selected].classList.add("selected");
    drawPlots();
  }
  function seek(frame) {
    const f = Math.min(Math.max(Math.round(Number(frame) || 0), 0), N - 1);
    current = f;
    if (!playing) pos = f;
    A.bodies.forEach((b, bi) => {
      const k = find(b.segments, f);
      if (k !== currentSeg[bi]) {
        if (currentSeg[bi] >= 0) boxesByBody[bi][currentSeg[bi]].classList.remove("current");
        if (k >= 0) boxesByBody[bi][k].classList.add("current");
        currentSeg[bi] = k;
      }
    });
    topBoxes.forEach(([boxes, list], i) => {
      const k = find(list, f);
      if (k !== topCurrent[i]) {
        if (topCurrent[i] >= 0) boxes[topCurrent[i]].classList.remove("current");
        if (k >= 0) boxes[k].classList.add("current");
        topCurrent[i] = k;
      }
    });
    cursor.style.left = `calc(170px + (100% - 180px) * ${f / N})`;
    scrub.value = String(f);
    clock.textContent = `frame ${f} / ${N} · ${fmt(secs(f), 3)} s`;
    drawPose();
    drawErrorTime();
    drawGaps();
    return f;
  }
  playBtn.addEventListener("click", () => {
    playing = !playing;
    playBtn.textContent = playing ? "Pause" : "Play";
    if (playing && current >= N - 1) pos = 0;
    if (playing) pos = current;
  });
  speedSel.addEventListener("change", () => { speed = +speedSel.value; });
  followBox.addEventListener("change", () => follow());
  frameBtn.addEventListener("click", () => frameSubject());
  scrub.addEventListener("input", () => seek(+scrub.value));
  let last = null;
  function loop(now) {
    if (playing && last !== null) {
      pos += (now - last) / 1000 * RATE * speed;
      if (pos >= N) pos = 0;
      if (Math.floor(pos) !== current) seek(Math.floor(pos));
    }
    last = now;
    if (scene) { orbit.update(); renderer.render(scene, camera); }
    requestAnimationFrame(loop);
  }
  window.addEventListener("resize", resize);
  window.mocapseg = { annotation: A, seek, frame: () => current, data: D, select: (bi) => { select(bi); return selected; }, camera: () => camera || null };
  if (bodyRows[0]) bodyRows[0].classList.add("selected");
  resize();
  // A link into the take (the library page's clips: report.html#frame=N) opens it at that frame.
  const atFrame = () => {
    const m = /(?:^|[#&])frame=(\d+)/.exec(location.hash);
    return m ? Math.min(+m[1], N - 1) : 0;
  };
  seek(atFrame());
  window.addEventListener("hashchange", () => seek(atFrame()));
  if (scene) renderer.render(scene, camera);
  requestAnimationFrame(loop);
})();
