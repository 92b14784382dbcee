// The report page in a real browser: Debian's Chromium (headless, software WebGL) driven by
// playwright-core. For each report given: no console error, no network request, a WebGL canvas that is
// not blank (pixels read back), as many boxes as the annotation has segments, episodes and activities,
// seek() moving the highlighted segment, a click on a box moving the cursor. Screenshots go to OUTDIR.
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

    if (errors.length) fail(name, `console errors: ${errors.slice(0, 3).join(" | ")}`);
    if (requests.length) fail(name, `network requests: ${requests.slice(0, 3).join(" | ")}`);
    console.log(`report ${name}: ${counts.seg[0]} segment, ${counts.episode[0]} episode, ${counts.activity[0]} activity, ${counts.contact[0]} contact boxes over ${counts.bodies} bodies; ` +
      `seek moved ${moved.want0} -> ${moved.want1}; click -> frame ${after.frame}; WebGL ${gl.w}x${gl.h}, ${gl.differ} drawn pixels; played to frame ${playedTo}; ` +
      `${errors.length} console errors, ${requests.length} requests; ${shot}`);
    await page.close();
  }
} finally {
  await context.close();
  rmSync(profile, { recursive: true, force: true });
}
console.log(`check_report: ${pages.length - failed.size} passed, ${failed.size} failed`);
process.exit(failed.size ? 1 : 0);
