// The library's page (`mocapseg library build ... --report`, DIR/index.html) in a real browser: Debian's
// Chromium (headless) driven by playwright-core, as the report check does. It checks: no console error and
// no network request; one row per motion of DIR/library.json, each with its name and as many clip links as
// the motion has clips; and that following a clip's link opens its take's report page with the cursor at
// the clip's first frame (the report reads #frame=N). Screenshots of the index and of the opened report go
// to OUTDIR.
// Usage: node scripts/check_library_page.mjs OUTDIR LIBRARY_DIR
import { chromium } from "playwright-core";
import { mkdtempSync, readFileSync, rmSync } from "node:fs";
import { tmpdir } from "node:os";
import { join, resolve } from "node:path";
import { pathToFileURL } from "node:url";

const [outDir, libDir] = process.argv.slice(2);
if (!outDir || !libDir) {
  console.error("usage: node scripts/check_library_page.mjs OUTDIR LIBRARY_DIR");
  process.exit(2);
}
const lib = JSON.parse(readFileSync(join(libDir, "library.json"), "utf8"));
const executablePath = process.env.CHROMIUM || "/usr/bin/chromium";
const profile = mkdtempSync(join(tmpdir(), "mocapseg-chromium-"));
const args = [
  "--headless=new", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
  "--disable-background-networking", "--disable-component-update", "--disable-sync",
  "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
];
let failures = 0;
const fail = (msg) => { failures++; console.log(`FAIL library page: ${msg}`); };
const context = await chromium.launchPersistentContext(profile, {
  executablePath, headless: true, args, viewport: { width: 1400, height: 1000 }, ignoreDefaultArgs: ["--headless"],
});
try {
  const page = await context.newPage();
  const errors = [], requests = [];
  page.on("console", (m) => { if (m.type() === "error") errors.push(m.text()); });
  page.on("pageerror", (e) => errors.push(String(e)));
  page.on("request", (r) => { if (!r.url().startsWith("file:")) requests.push(r.url()); });
  const url = pathToFileURL(resolve(libDir, "index.html")).href;
  await page.goto(url, { waitUntil: "load" });
  const rows = await page.evaluate(() => [...document.querySelectorAll("tr.motion")].map((tr) => ({
    id: +tr.dataset.motion,
    text: tr.innerText,
    clips: [...tr.querySelectorAll(".clip")].map((a) => ({ href: a.getAttribute("href"), start: +a.dataset.start,
      end: +a.dataset.end, motion: +a.dataset.motion })),
  })));
  if (rows.length !== lib.motions.length) fail(`${rows.length} motion rows, library.json has ${lib.motions.length}`);
  for (const m of lib.motions) {
    const r = rows.find((x) => x.id === m.id);
    if (!r) { fail(`motion ${m.id} has no row`); continue; }
    if (!r.text.includes(m.name)) fail(`motion ${m.id}'s row does not show its name ${JSON.stringify(m.name)}`);
    if (r.clips.length !== m.clips) fail(`motion ${m.id}: ${r.clips.length} clips shown, ${m.clips} in library.json`);
    if (r.clips.some((c) => c.motion !== m.id || !(c.start < c.end))) fail(`motion ${m.id}: a clip's data is wrong`);
  }
  await page.screenshot({ path: join(outDir, "library-index.png"), fullPage: false });
  // follow a clip that does not start at frame 0, so that the seek is seen
  const clip = rows.flatMap((r) => r.clips).find((c) => c.href && c.start > 0);
  if (!clip) fail("no clip with a report link and a start past frame 0");
  else {
    await page.click(`a.clip[href="${clip.href}"]`);
    await page.waitForFunction(() => window.mocapseg && typeof window.mocapseg.frame === "function", null, { timeout: 30000 });
    await page.waitForTimeout(300);
    const frame = await page.evaluate(() => window.mocapseg.frame());
    if (frame !== clip.start) fail(`the clip's link ${clip.href} opened the report at frame ${frame}, not ${clip.start}`);
    await page.screenshot({ path: join(outDir, "library-clip.png"), fullPage: false });
    console.log(`library page: ${rows.length} motions, ${rows.reduce((s, r) => s + r.clips.length, 0)} clips; ${clip.href} opens at frame ${frame}`);
  }
  if (errors.length) fail(`console errors: ${errors.join(" | ")}`);
  if (requests.length) fail(`network requests: ${requests.join(" ")}`);
} finally {
  await context.close();
  rmSync(profile, { recursive: true, force: true });
}
if (failures) {
  console.log(`check_library_page: ${failures} failures`);
  process.exit(1);
}
console.log("check_library_page: OK");
