// Makes a copy of a report page whose annotation has whole-body activities (two made-up ones over the
// first and second half of the take), so that the browser check also sees the activity row rendered
// while no analysis fills `whole_body.activities` yet. Usage: node scripts/report_with_activities.mjs IN OUT
import { readFileSync, writeFileSync } from "node:fs";

const [src, dst] = process.argv.slice(2);
const html = readFileSync(src, "utf8");
const open = '<script id="mocapseg-data" type="application/json">';
const a = html.indexOf(open) + open.length, b = html.indexOf("</script>", a);
const data = JSON.parse(html.slice(a, b));
const ann = data.annotation, n = ann.frames, half = Math.floor(n / 2), rate = ann.frame_rate;
ann.whole_body = ann.whole_body || { intervals: [[0, n]], symbols: [0], labels: {}, episodes: [] };
ann.whole_body.activities = [
  { id: 0, start: 0, end: half, start_time: 0, end_time: half / rate, label: "first half (test)", episodes: [] },
  { id: 1, start: half, end: n, start_time: half / rate, end_time: n / rate, label: "second half (test)", episodes: [] },
];
const json = JSON.stringify(data).replace(/</g, "\\u003c").replace(/>/g, "\\u003e").replace(/&/g, "\\u0026");
writeFileSync(dst, html.slice(0, a) + json + html.slice(b));
