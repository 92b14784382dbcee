// The static SVG timelines against a real renderer's output: for each pair SVG PNG (the PNG made by
// rsvg-convert from the SVG), the PNG has the SVG's width and height, is not blank (enough pixels off
// the white background, several colours), and the SVG has one segment <rect> per segment of the
// annotation embedded in the HTML report made with it.
// Usage: node scripts/check_svg.mjs REPORT.html TIMELINE.svg TIMELINE.png [...]
import { readFileSync } from "node:fs";
import { inflateSync } from "node:zlib";

function decodePng(buf) {
  if (buf.readUInt32BE(0) !== 0x89504e47) throw new Error("not a PNG");
  let off = 8, width = 0, height = 0, depth = 0, type = 0;
  const idat = [];
  while (off < buf.length) {
    const len = buf.readUInt32BE(off), kind = buf.toString("ascii", off + 4, off + 8);
    const data = buf.subarray(off + 8, off + 8 + len);
    if (kind === "IHDR") { width = data.readUInt32BE(0); height = data.readUInt32BE(4); depth = data[8]; type = data[9]; if (data[12]) throw new Error("interlaced PNG"); }
    if (kind === "IDAT") idat.push(data);
    off += 12 + len;
  }
  const channels = { 2: 3, 6: 4, 0: 1, 4: 2 }[type];
  if (depth !== 8 || !channels) throw new Error(`PNG colour type ${type} depth ${depth} not handled`);
  const raw = inflateSync(Buffer.concat(idat));
  const stride = width * channels, px = Buffer.alloc(height * stride);
  for (let y = 0; y < height; y++) {
    const f = raw[y * (stride + 1)], src = raw.subarray(y * (stride + 1) + 1, (y + 1) * (stride + 1));
    for (let x = 0; x < stride; x++) {
      const a = x >= channels ? px[y * stride + x - channels] : 0, b = y ? px[(y - 1) * stride + x] : 0;
      const c = x >= channels && y ? px[(y - 1) * stride + x - channels] : 0;
      let v = src[x];
      if (f === 1) v += a; else if (f === 2) v += b; else if (f === 3) v += (a + b) >> 1;
      else if (f === 4) { const p = a + b - c, pa = Math.abs(p - a), pb = Math.abs(p - b), pc = Math.abs(p - c); v += pa <= pb && pa <= pc ? a : pb <= pc ? b : c; }
      px[y * stride + x] = v & 255;
    }
  }
  return { width, height, channels, px };
}

const args = process.argv.slice(2);
let failed = 0, passed = 0;
for (let i = 0; i + 2 < args.length; i += 3) {
  const [html, svgPath, pngPath] = args.slice(i, i + 3);
  const page = readFileSync(html, "utf8");
  const m = page.match(/<script id="mocapseg-data" type="application\/json">([\s\S]*?)<\/script>/);
  const a = JSON.parse(m[1]).annotation;
  const svg = readFileSync(svgPath, "utf8");
  const w = +svg.match(/<svg[^>]* width="([\d.]+)"/)[1], h = +svg.match(/<svg[^>]* height="([\d.]+)"/)[1];
  const png = decodePng(readFileSync(pngPath));
  const segs = (svg.match(/<rect class="seg"/g) || []).length;
  const want = a.bodies.reduce((s, b) => s + b.segments.length, 0);
  const colours = new Set();
  let ink = 0;
  for (let p = 0; p < png.width * png.height; p++) {
    const o = p * png.channels, r = png.px[o], g = png.px[o + 1], b = png.px[o + 2];
    if (r + g + b < 700) ink++;
    colours.add((r << 16) | (g << 8) | b);
  }
  const problems = [];
  if (png.width !== Math.round(w) || png.height !== Math.round(h)) problems.push(`PNG ${png.width}x${png.height}, SVG ${w}x${h}`);
  if (ink < png.width * png.height * 0.05 || colours.size < 8) problems.push(`blank: ${ink} inked pixels, ${colours.size} colours`);
  if (segs !== want) problems.push(`${segs} segment rects, the annotation has ${want} segments`);
  if (problems.length) { failed++; console.log(`FAIL ${svgPath}: ${problems.join("; ")}`); }
  else { passed++; console.log(`svg ${svgPath}: ${png.width}x${png.height} PNG, ${segs} segment rects, ${ink} inked pixels, ${colours.size} colours`); }
}
console.log(`check_svg: ${passed} passed, ${failed} failed`);
process.exit(failed || !passed ? 1 : 0);
