// The report page in a real browser: Debian's Chromium (headless, software WebGL) driven by
// playwright-core. For each report given: no console error, no network request, a WebGL canvas that is
// not blank (pixels read back), as many boxes as the annotation has segments, episodes and activities,
// seek() moving the highlighted segment, a click on a box moving the cursor; the 3-D view framing the
// subject at load and following it to the last frame; warnings folded one line per kind; the gaps panel
// a plot or a sentence, never empty; the chosen K's error never below an error–K curve that claims to be
// exact, and an upper bound said to be one. Screenshots go to OUTDIR.
// Usage: node scripts/check_report.mjs OUTDIR REPORT.html...
import { chromium } from "playwright-core";
import { mkdtempSync, rmSync } from "node:fs";
import { tmpdir } from "node:os";
import { join, basename, resolve } from "node:path";
import { pathToFileURL } from "node:url";

const [outDir, ...pages] = process.argv.slice(2);
if (!outDir || pages.length === 0) {
  console.error("usage: node scripts/check_report.mjs OUTDIR REPORT.html...");
  process.exit(2);
}
const executablePath = process.env.CHROMIUM || "/usr/bin/chromium";
const profile = mkdtempSync(join(tmpdir(), "mocapseg-chromium-"));
const args = [
  "--headless=new", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
  "--disable-background-networking", "--disable-component-update", "--disable-sync",
  "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
];
const failed = new Set();
const fail = (page, msg) => { failed.add(page); console.log(`FAIL ${page}: ${msg}`); };
const context = await chromium.launchPersistentContext(profile, {
  executablePath, headless: true, args, viewport: { width: 1400, height: 1000 }, ignoreDefaultArgs: ["--headless"],
});
try {
  for (const file of pages) {
    const name = basename(file, ".html");
    const url = pathToFileURL(resolve(file)).href;
    const page = await context.newPage();
    const errors = [], requests = [];
    page.on("console", (m) => { if (m.type() === "error") errors.push(m.text()); });
    page.on("pageerror", (e) => errors.push(String(e)));
    page.on("request", (r) => { if (r.url() !== url) requests.push(r.url()); });
    await page.goto(url, { waitUntil: "load" });
    await page.waitForFunction(() => window.mocapseg && typeof window.mocapseg.seek === "function", null, { timeout: 20000 });
    await page.waitForTimeout(500);

    // The 3-D view frames the subject: the seen points of the pose on screen, projected by the page's own
    // camera (its pose data decoded here), at load and, with follow on (the default), at the last frame.
    const framing = async () => page.evaluate(() => {
      const m = window.mocapseg, cam = m.camera && m.camera(), P = m.data.pose;
      const cv = document.querySelector("#view canvas");
      if (!cam || !cv || !P.frames) return null;
      const raw = Uint8Array.from(atob(P.data), (c) => c.charCodeAt(0)), q = new DataView(raw.buffer);
      const n = P.names.length, pf = Math.min(Math.floor(m.frame() / P.step), P.frames - 1);
      const w = cv.clientWidth, h = cv.clientHeight;
      const xs = [], ys = [];
      for (let i = 0; i < n; i++) {
        const v = [0, 1, 2].map((c) => q.getInt16(((pf * n + i) * 3 + c) * 2, true));
        if (v[0] === -32768) continue;
        const p = new THREE.Vector3(...v.map((x, c) => P.centre[c] + x * P.scale)).project(cam);
        xs.push((p.x + 1) / 2 * w); ys.push((1 - p.y) / 2 * h);
      }
      if (!xs.length) return null;
      const box = [Math.min(...xs), Math.min(...ys), Math.max(...xs), Math.max(...ys)];
      return { w, h, box, fill: Math.max((box[2] - box[0]) / w, (box[3] - box[1]) / h), frame: m.frame() };
    });
    const inside = (f) => f.box[0] >= 0 && f.box[1] >= 0 && f.box[2] <= f.w && f.box[3] <= f.h;
    const fr0 = await framing();
    let frEnd = null, frStill = null;
    if (fr0) {
      await page.evaluate(() => window.mocapseg.seek(window.mocapseg.annotation.frames - 1));
      await page.waitForTimeout(200);
      frEnd = await framing();
      // follow off: the camera stays where it is (to OrbitControls' rounding) while the take moves on
      const before = await page.evaluate(() => {
        window.mocapseg.seek(0); // following, to the first frame
        document.getElementById("follow").click();
        return window.mocapseg.camera().position.toArray();
      });
      await page.evaluate(() => window.mocapseg.seek(window.mocapseg.annotation.frames - 1));
      const frOff = await framing();
      const still = await page.evaluate((before) => {
        const after = window.mocapseg.camera().position.toArray();
        document.getElementById("follow").click();
        return { checked: document.getElementById("follow").checked, moved: Math.hypot(...after.map((v, i) => v - before[i])) };
      }, before);
      frStill = { ...still, off: frOff };
      await page.evaluate(() => window.mocapseg.seek(0));
      if (!(fr0.fill >= 0.35 && inside(fr0))) fail(name, `3-D view at load: the subject spans ${(100 * fr0.fill).toFixed(0)}% of the view, box ${fr0.box.map((v) => v.toFixed(0))} in ${fr0.w}x${fr0.h}`);
      if (!(frEnd.fill >= 0.35 && inside(frEnd))) fail(name, `3-D view at the last frame, following: the subject spans ${(100 * frEnd.fill).toFixed(0)}%, box ${frEnd.box.map((v) => v.toFixed(0))} in ${frEnd.w}x${frEnd.h}`);
      if (!still.checked || !(still.moved < 1e-6)) fail(name, `follow off: the camera moved ${still.moved} (follow checked again: ${still.checked})`);
    } else fail(name, "3-D view: no camera or no pose to frame");

    // Warnings: one line per kind, its count and its bodies on demand; the timeline still on the first
    // screen.
    const warn = await page.evaluate(() => {
      const a = window.mocapseg.annotation, kinds = new Map();
      for (const x of a.warnings || []) kinds.set(x.kind, (kinds.get(x.kind) || []).concat([x]));
      const box = document.getElementById("warnings");
      const lines = box ? [...box.children] : [];
      const bad = [];
      for (const [kind, list] of kinds) {
        const e = lines.find((x) => x.dataset.kind === kind);
        if (!e) { bad.push(`${kind}: no line`); continue; }
        if (list.length > 1) {
          if (e.tagName !== "DETAILS" || +e.dataset.count !== list.length) { bad.push(`${kind}: ${list.length} warnings not folded with their count`); continue; }
          if (!e.querySelector("summary").textContent.includes(String(list.length))) bad.push(`${kind}: the count is not on the line`);
          e.open = true;
          const shown = e.innerText;
          const missing = list.filter((x) => !shown.includes(x.body || x.message));
          if (missing.length) bad.push(`${kind}: ${missing.length} names not shown when opened`);
          e.open = false;
        }
      }
      const height = box ? box.getBoundingClientRect().height : 0;
      return { warnings: (a.warnings || []).length, kinds: kinds.size, lines: lines.length, bad, height,
        timelineTop: document.getElementById("timeline").getBoundingClientRect().top + window.scrollY };
    });
    if (warn.lines !== warn.kinds) fail(name, `${warn.lines} warning lines for ${warn.kinds} kinds of warning`);
    for (const b of warn.bad) fail(name, `warnings: ${b}`);
    if (warn.timelineTop > 1000) fail(name, `the timeline starts at ${warn.timelineTop} px, below the first screen`);

    // The gaps panel is never an empty plot: a plot of the gaps, or a sentence saying why there is none.
    const gapsPanel = await page.evaluate(() => {
      const g = window.mocapseg.data.gaps, p = document.getElementById("gaps");
      const cv = p.querySelector("canvas");
      return { kind: window.mocapseg.data.pose.kind, has: !!g, any: !!g && g.missing.some((m) => m > 0), text: p.innerText, canvas: cv.offsetHeight };
    });
    if (gapsPanel.any ? !(gapsPanel.canvas > 0 && /with gaps/.test(gapsPanel.text)) : !(gapsPanel.canvas === 0 && /No gaps/.test(gapsPanel.text)))
      fail(name, `gaps panel: canvas ${gapsPanel.canvas} px, text "${gapsPanel.text.replace(/\s+/g, " ")}"`);
    if (gapsPanel.kind === "skeleton" && !/skeleton/.test(gapsPanel.text)) fail(name, "gaps panel: a skeleton take's panel does not say why it has no gaps");

    // Error–K: the chosen K's error is never below a curve entry that claims to be exact (no K-segmentation
    // is), nor here below the upper bound (the chosen key frames are among its candidates); a body whose
    // curve is an upper bound anywhere says so.
    const errk = await page.evaluate(() => {
      const m = window.mocapseg, a = m.annotation, curves = m.data.curves || [];
      const out = { exact: 0, mixed: 0, upper: 0, none: 0, bad: [] };
      a.bodies.forEach((b, bi) => {
        const c = curves[bi];
        m.select(bi);
        const panel = document.getElementById("errk"), note = panel.querySelector(".note").textContent;
        if (!c) { out.none++; return; }
        const K = b.segments.length, chosen = b.segments.reduce((s, g) => s + g.error, 0);
        const ex = c.exact || [], v = c.opt[K - 1];
        const allExact = ex.length === c.opt.length && ex.every((e) => e), noneExact = !ex.some((e) => e);
        out[allExact ? "exact" : noneExact ? "upper" : "mixed"]++;
        if (v !== null && v !== undefined && chosen < v * (1 - 1e-9))
          out.bad.push(`${b.name}: chosen K=${K} error ${chosen.toExponential(3)} below the ${ex[K - 1] ? "exact" : "upper-bound"} curve ${v.toExponential(3)}`);
        if (!allExact && !/upper bound/.test(note)) out.bad.push(`${b.name}: an upper bound, and the note does not say so`);
        if (allExact && !/\(exact\)/.test(note)) out.bad.push(`${b.name}: exact, and the note does not say so`);
        if (panel.dataset.curve !== (allExact ? "exact" : noneExact ? "upper-bound" : "mixed")) out.bad.push(`${b.name}: panel says ${panel.dataset.curve}`);
      });
      m.select(0);
      return out;
    });
    for (const b of errk.bad.slice(0, 5)) fail(name, `error–K: ${b}`);
    if (errk.bad.length > 5) fail(name, `error–K: ${errk.bad.length - 5} more`);

    // sparse keys (report --key-error D): the error plot ticks each body's key frames and its note gives
    // the keys; a body without keys gets neither. A page named *keys* must have bodies with keys.
    const keys = await page.evaluate(() => {
      const m = window.mocapseg, a = m.annotation, out = { bodies: 0, bad: [] };
      a.bodies.forEach((b, bi) => {
        m.select(bi);
        const c = document.querySelector("#errtime canvas"), note = document.getElementById("keys").textContent;
        if (!b.keys) {
          if (c.dataset.keys !== undefined || note) out.bad.push(`${b.name}: key ticks without keys`);
          return;
        }
        out.bodies++;
        if (+c.dataset.keys !== b.keys.frames.length) out.bad.push(`${b.name}: ${c.dataset.keys} ticks for ${b.keys.frames.length} key frames`);
        if (!note.includes(`${b.keys.keys} keys at ${b.keys.frames.length} of`)) out.bad.push(`${b.name}: the note "${note}" does not give the keys`);
      });
      m.select(0);
      return out;
    });
    for (const b of keys.bad.slice(0, 5)) fail(name, `keys: ${b}`);
    if (/keys/.test(name) && keys.bodies === 0) fail(name, "keys: a --key-error page with no body's keys");

    // box counts against the annotation
    const counts = await page.evaluate(() => {
      const a = window.mocapseg.annotation;
      const wb = a.whole_body || {};
      return {
        seg: [document.querySelectorAll(".seg").length, a.bodies.reduce((s, b) => s + b.segments.length, 0)],
        episode: [document.querySelectorAll(".episode").length,
          (wb.episodes || []).length + a.bodies.reduce((s, b) => s + (b.episodes || []).length, 0)],
        activity: [document.querySelectorAll(".activity").length, (wb.activities || []).length],
        contact: [document.querySelectorAll(".contact").length, a.bodies.reduce((s, b) => s + (b.contacts || []).length, 0)],
        attrs: [...document.querySelectorAll(".seg, .episode, .activity, .contact")].every((e) =>
          e.dataset.body !== undefined && /^\d+$/.test(e.dataset.start) && /^\d+$/.test(e.dataset.end) && +e.dataset.start < +e.dataset.end),
        bodies: a.bodies.length,
        rate: [(document.body.innerText.match(/frames @ ([0-9.]+) Hz/) || [])[1], a.frame_rate],
      };
    });
    for (const k of ["seg", "episode", "activity", "contact"]) {
      if (counts[k][0] !== counts[k][1]) fail(name, `${counts[k][0]} .${k} boxes, the annotation has ${counts[k][1]}`);
    }
    if (counts.seg[1] === 0) fail(name, "no segment at all");
    // the rate as a person writes it: short, and the file's within single precision
    const [shown, rate] = counts.rate;
    if (!shown || shown.length > 10 || Math.abs(+shown - rate) > rate * 1e-7) fail(name, `rate shown as ${shown} for ${rate}`);
    if (!counts.attrs) fail(name, "a box lacks data-body/data-start/data-end");

    // seek() moves the highlighted segment: the body with the most segments, from its first to its last
    const moved = await page.evaluate(() => {
      const a = window.mocapseg.annotation;
      let bi = 0;
      a.bodies.forEach((b, i) => { if (b.segments.length > a.bodies[bi].segments.length) bi = i; });
      const b = a.bodies[bi];
      const cur = () => {
        const e = [...document.querySelectorAll(".seg.current")].find((x) => x.dataset.body === b.name);
        return e ? `${e.dataset.start}-${e.dataset.end}` : null;
      };
      const first = b.segments[0], last = b.segments[b.segments.length - 1];
      const f0 = window.mocapseg.seek(first.start);
      const c0 = cur();
      const f1 = window.mocapseg.seek(last.start);
      const c1 = cur();
      return { k: b.segments.length, f0, f1, c0, c1, want0: `${first.start}-${first.end}`, want1: `${last.start}-${last.end}`, frame: window.mocapseg.frame() };
    });
    if (moved.c0 !== moved.want0 || moved.c1 !== moved.want1) fail(name, `seek: highlighted ${moved.c0} then ${moved.c1}, expected ${moved.want0} then ${moved.want1}`);
    if (moved.k > 1 && moved.c0 === moved.c1) fail(name, "seek did not move the highlighted segment");
    if (moved.frame !== moved.f1) fail(name, `frame() is ${moved.frame} after seek(${moved.f1})`);

    // the whole-body rows follow the cursor too: each activity is highlighted at its own start
    const acts = await page.evaluate(() => {
      const list = (window.mocapseg.annotation.whole_body || {}).activities || [];
      return list.map((x) => {
        window.mocapseg.seek(x.start);
        const e = document.querySelector(".activity.current");
        return e ? +e.dataset.start === x.start && +e.dataset.end === x.end : false;
      });
    });
    if (acts.some((ok) => !ok)) fail(name, `seek: activity highlight wrong (${acts})`);

    // a click on a box (the middle segment of the body with the most segments) moves the cursor to its start
    await page.evaluate(() => window.mocapseg.seek(0));
    const target = await page.evaluate(() => {
      const a = window.mocapseg.annotation, most = a.bodies.reduce((m, b) => (b.segments.length > m.segments.length ? b : m), a.bodies[0]);
      const boxes = [...document.querySelectorAll(".seg")].filter((e) => e.dataset.body === most.name);
      const e = boxes[Math.floor(boxes.length / 2)];
      e.scrollIntoView({ block: "center" });
      return +e.dataset.start;
    });
    const mid = await page.evaluate(() => {
      const a = window.mocapseg.annotation, most = a.bodies.reduce((m, b) => (b.segments.length > m.segments.length ? b : m), a.bodies[0]);
      const boxes = [...document.querySelectorAll(".seg")].filter((e) => e.dataset.body === most.name);
      const r = boxes[Math.floor(boxes.length / 2)].getBoundingClientRect();
      return { x: r.left + r.width / 2, y: r.top + r.height / 2 };
    });
    const cursorBefore = await page.evaluate(() => document.getElementById("cursor").getBoundingClientRect().left);
    await page.mouse.click(mid.x, mid.y);
    const after = await page.evaluate(() => ({ frame: window.mocapseg.frame(), left: document.getElementById("cursor").getBoundingClientRect().left }));
    if (after.frame !== target) fail(name, `click on a box starting at ${target}: frame() is ${after.frame}`);
    if (target > 0 && !(after.left > cursorBefore)) fail(name, `click: the cursor did not move (${cursorBefore} -> ${after.left})`);

    // WebGL canvas not blank: read its pixels back (preserveDrawingBuffer) and count distinct colours
    await page.evaluate(() => window.mocapseg.seek(Math.floor(window.mocapseg.annotation.frames / 3)));
    await page.waitForTimeout(300);
    const gl = await page.evaluate(() => {
      const c = document.querySelector("#view canvas");
      if (!c) return { ok: false, why: "no canvas" };
      const ctx = c.getContext("webgl2") || c.getContext("webgl");
      if (!ctx) return { ok: false, why: "no WebGL context" };
      const w = ctx.drawingBufferWidth, h = ctx.drawingBufferHeight;
      const px = new Uint8Array(w * h * 4);
      ctx.readPixels(0, 0, w, h, ctx.RGBA, ctx.UNSIGNED_BYTE, px);
      const bg = [px[0], px[1], px[2]];
      let differ = 0;
      const colours = new Set();
      for (let i = 0; i < px.length; i += 4) {
        if (Math.abs(px[i] - bg[0]) + Math.abs(px[i + 1] - bg[1]) + Math.abs(px[i + 2] - bg[2]) > 30) differ++;
        if (i % 64 === 0) colours.add((px[i] << 16) | (px[i + 1] << 8) | px[i + 2]);
      }
      return { ok: true, w, h, differ, colours: colours.size, renderer: ctx.getParameter(ctx.VERSION) };
    });
    if (!gl.ok) fail(name, `WebGL: ${gl.why}`);
    else if (gl.differ < 200 || gl.colours < 3) fail(name, `WebGL canvas looks blank: ${gl.differ} pixels off the background, ${gl.colours} colours`);

    // play for a moment: the frame advances
    await page.click("#play");
    await page.waitForTimeout(700);
    await page.click("#play");
    const playedTo = await page.evaluate(() => window.mocapseg.frame());

    await page.evaluate(() => { window.mocapseg.seek(Math.floor(window.mocapseg.annotation.frames * 0.4)); window.scrollTo(0, 0); });
    await page.waitForTimeout(200);
    const shot = join(outDir, `${name}.png`);
    await page.screenshot({ path: shot, fullPage: true });
    // hover a box to show its tooltip in a second shot
    const hover = await page.evaluate(() => {
      const e = document.querySelector(".trow.body .seg.current") || document.querySelector(".seg");
      const r = e.getBoundingClientRect();
      return { x: r.left + r.width / 2, y: r.top + r.height / 2 };
    });
    await page.mouse.move(hover.x, hover.y);
    await page.waitForTimeout(100);
    await page.screenshot({ path: join(outDir, `${name}-hover.png`), clip: { x: 0, y: Math.max(0, hover.y - 300), width: 1400, height: 500 } });

    // a third shot: the warnings opened, and the error–K curve of a body that is exact only in part
    // (else the first body)
    await page.evaluate(() => {
      for (const d of document.querySelectorAll("#warnings details")) d.open = true;
      const curves = window.mocapseg.data.curves || [];
      const bi = curves.findIndex((c) => c && (c.exact || []).some((e) => e) && !(c.exact || []).every((e) => e));
      window.mocapseg.select(Math.max(bi, 0));
      window.scrollTo(0, 0);
    });
    await page.mouse.move(0, 0);
    await page.waitForTimeout(100);
    await page.screenshot({ path: join(outDir, `${name}-panels.png`), clip: { x: 0, y: 0, width: 1400, height: 720 } });

    if (errors.length) fail(name, `console errors: ${errors.slice(0, 3).join(" | ")}`);
    if (requests.length) fail(name, `network requests: ${requests.slice(0, 3).join(" | ")}`);
    console.log(`report ${name}: ${counts.seg[0]} segment, ${counts.episode[0]} episode, ${counts.activity[0]} activity, ${counts.contact[0]} contact boxes over ${counts.bodies} bodies; ` +
      `seek moved ${moved.want0} -> ${moved.want1}; click -> frame ${after.frame}; WebGL ${gl.w}x${gl.h}, ${gl.differ} drawn pixels; played to frame ${playedTo}; ` +
      `${errors.length} console errors, ${requests.length} requests; ${shot}`);
    console.log(`  view: subject ${fr0 ? (100 * fr0.fill).toFixed(0) : "–"}% of the view at load, ${frEnd ? (100 * frEnd.fill).toFixed(0) : "–"}% at the last frame following ` +
      `(box ${frEnd ? frEnd.box.map((v) => v.toFixed(0)).join(",") : "–"} in ${frEnd ? `${frEnd.w}x${frEnd.h}` : "–"}), camera moved ${frStill ? frStill.moved.toFixed(3) : "–"} with follow off ` +
      `(the subject then at ${frStill && frStill.off ? frStill.off.box.map((v) => v.toFixed(0)).join(",") : "–"}${frStill && frStill.off && !inside(frStill.off) ? ", out of view" : ""}); ` +
      `warnings ${warn.warnings} in ${warn.lines} lines (${warn.kinds} kinds, ${warn.height.toFixed(0)} px), timeline at ${warn.timelineTop.toFixed(0)} px; ` +
      `gaps panel ${gapsPanel.canvas ? "plot" : "note"}: "${gapsPanel.text.split("\n").slice(-1)[0].slice(0, 70)}"; ` +
      `error–K bodies: ${errk.exact} exact, ${errk.mixed} exact in part, ${errk.upper} upper bound, ${errk.none} without a curve, ${errk.bad.length} wrong`);
    await page.close();
  }
} finally {
  await context.close();
  rmSync(profile, { recursive: true, force: true });
}
console.log(`check_report: ${pages.length - failed.size} passed, ${failed.size} failed`);
process.exit(failed.size ? 1 : 0);
