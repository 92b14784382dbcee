//! `mocapseg report` and `batch --report` as a user meets them: the page's inlined data against the same
//! analysis from `segment --json`, the poses against the take's own forward kinematics, the error–K curve
//! against the chosen segmentation, the SVG's boxes, and the refusals. (The page in a real browser is
//! scripts/check_report.sh.)

use serde_json::Value;

#[path = "support/cli.rs"]
mod cli_support;
use cli_support::{bin, run, sample, stderr, tmp};

/// The JSON document inlined in a report page.
fn page_data(html: &str) -> Value {
    let open = "<script id=\"mocapseg-data\" type=\"application/json\">";
    let a = html.find(open).expect("the data element") + open.len();
    let b = a + html[a..].find("</script>").unwrap();
    serde_json::from_str(&html[a..b]).expect("the data is JSON")
}

fn base64_decode(s: &str) -> Vec<u8> {
    let val = |c: u8| match c {
        b'A'..=b'Z' => c - b'A',
        b'a'..=b'z' => c - b'a' + 26,
        b'0'..=b'9' => c - b'0' + 52,
        b'+' => 62,
        b'/' => 63,
        _ => panic!("not base64: {c}"),
    } as u32;
    let mut out = Vec::new();
    for chunk in s.as_bytes().chunks(4) {
        let pad = chunk.iter().filter(|&&c| c == b'=').count();
        let n = chunk.iter().filter(|&&c| c != b'=').fold(0u32, |n, &c| n << 6 | val(c)) << (6 * pad);
        let bytes = [(n >> 16) as u8, (n >> 8) as u8, n as u8];
        out.extend_from_slice(&bytes[..3 - pad]);
    }
    out
}

#[test]
fn the_page_carries_the_analysis_the_poses_and_the_curves() {
    let d = tmp("bvh");
    let page = d.join("xia.html");
    let svg = d.join("xia.svg");
    let input = sample("xia_angry_13_000.bvh");
    let o = run(bin().arg("report").arg(&input).arg("-o").arg(&page).arg("--svg").arg(&svg));
    assert!(o.status.success(), "{}", stderr(&o));
    let html = std::fs::read_to_string(&page).unwrap();
    // self-contained: no external script, style or image
    for bad in ["<script src", "<link", "<img", "@import", "url(http"] {
        assert!(!html.contains(bad), "the page refers to an outside resource: {bad}");
    }
    assert!(html.contains(mocapseg::write::report::THREE_JS), "the three.js build is inlined as committed");
    let data = page_data(&html);

    // the annotation is the one `segment --episodes --json` gives with the same options
    let o = run(bin().arg("segment").arg(&input).args(["--episodes", "--json"]));
    assert!(o.status.success(), "{}", stderr(&o));
    let segment: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(data["annotation"], segment);
    let bodies = segment["bodies"].as_array().unwrap();
    assert!(segment["whole_body"]["episodes"].as_array().is_some_and(|e| !e.is_empty()));

    // poses: every 4th frame of the 120 Hz take, joints then end sites, within a quantum of our own FK
    let take = mocapseg::read::open(&input, &Default::default()).unwrap();
    let sk = take.skeleton.as_ref().unwrap();
    let pose = &data["pose"];
    assert_eq!(pose["kind"], "skeleton");
    assert_eq!(pose["step"], 4);
    let frames = pose["frames"].as_u64().unwrap() as usize;
    assert_eq!(frames, take.frames.div_ceil(4));
    let names = pose["names"].as_array().unwrap();
    let ends: usize = sk.joints.iter().map(|j| j.end_sites.len()).sum();
    assert_eq!(names.len(), sk.joints.len() + ends);
    let bytes = base64_decode(pose["data"].as_str().unwrap());
    assert_eq!(bytes.len(), frames * names.len() * 6);
    let scale = pose["scale"].as_f64().unwrap();
    let centre: Vec<f64> = pose["centre"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    let mut worst = 0.0f64;
    for pf in [0, frames / 2, frames - 1] {
        let world = sk.world_positions(pf * 4);
        for (j, p) in world.iter().enumerate() {
            for c in 0..3 {
                let o = ((pf * names.len() + j) * 3 + c) * 2;
                let q = i16::from_le_bytes([bytes[o], bytes[o + 1]]) as f64;
                worst = worst.max((centre[c] + q * scale - p[c]).abs());
            }
        }
    }
    assert!(worst <= scale * 0.5 + 1e-6, "pose off by {worst} m (quantum {scale} m)");
    // every body has bones or points to highlight; a joint's body, the bones that hang off the joint
    let (pts, edges) = (pose["body_points"].as_array().unwrap(), pose["body_edges"].as_array().unwrap());
    for ((b, p), e) in bodies.iter().zip(pts).zip(edges) {
        let (p, e) = (p.as_array().unwrap(), e.as_array().unwrap());
        assert!(!p.is_empty() || !e.is_empty(), "nothing to highlight for {}", b["name"]);
        if let Some(j) = names.iter().position(|n| *n == b["name"]) {
            let all = pose["edges"].as_array().unwrap();
            assert!(e.iter().all(|i| all[i.as_u64().unwrap() as usize][0] == j));
            assert_eq!(e.len(), all.iter().filter(|x| x[0] == j).count(), "{}", b["name"]);
        }
    }

    // the error–K curve: exact at this length (stride 1); OPT(K) is at most the chosen K-segmentation's
    // summed error, and the curve reaches at least K + 10 (or the take's frames over min_len)
    let curves = data["curves"].as_array().unwrap();
    assert_eq!(curves.len(), bodies.len());
    for (b, c) in bodies.iter().zip(curves) {
        assert_eq!(c["body"], b["name"]);
        assert_eq!(c["stride"], 1);
        let exact = c["exact"].as_array().unwrap();
        assert_eq!(exact.len(), c["opt"].as_array().unwrap().len());
        assert!(exact.iter().all(|e| e == true), "{}: stride 1, and not every K exact", b["name"]);
        let segs = b["segments"].as_array().unwrap();
        let k = segs.len();
        let opt: Vec<f64> =
            c["opt"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap_or(f64::INFINITY)).collect();
        assert_eq!(opt.len(), (2 * k).max(k + 10).min(take.frames / 2));
        let chosen: f64 = segs.iter().map(|g| g["error"].as_f64().unwrap()).sum();
        assert!(
            opt[k - 1] <= chosen * (1.0 + 1e-9) + 1e-12,
            "{}: OPT({k}) {} > chosen {chosen}",
            b["name"],
            opt[k - 1]
        );
        assert!(opt.last().unwrap() <= &opt[0]);
    }

    // the SVG: one segment rect per segment, each with the page's attributes
    let svg = std::fs::read_to_string(&svg).unwrap();
    assert!(svg.starts_with("<svg xmlns=\"http://www.w3.org/2000/svg\""));
    let total: usize = bodies.iter().map(|b| b["segments"].as_array().unwrap().len()).sum();
    assert_eq!(svg.matches("<rect class=\"seg\" data-body=").count(), total);
    // and one contact bar per floor contact, at its frames (xia's angry walk plants both feet)
    let mut contacts = 0;
    for b in bodies {
        for c in b["contacts"].as_array().into_iter().flatten() {
            let at = format!(
                "<rect class=\"contact\" data-body=\"{}\" data-start=\"{}\" data-end=\"{}\"",
                b["name"].as_str().unwrap(),
                c["start"],
                c["end"]
            );
            assert!(svg.contains(&at), "no {at}");
            contacts += 1;
        }
    }
    assert!(contacts >= 2, "{contacts} contacts");
    assert_eq!(svg.matches("<rect class=\"contact\"").count(), contacts);
    // the rate as a person writes it: short, and the file's within single precision
    let shown = svg.split(" frames @ ").nth(1).and_then(|t| t.split(" Hz").next()).unwrap();
    let rate = segment["frame_rate"].as_f64().unwrap();
    assert!(
        shown.len() <= 10 && (shown.parse::<f64>().unwrap() - rate).abs() <= rate * 1e-7,
        "{shown} Hz for {rate}"
    );
    assert!(svg.trim_end().ends_with("</svg>"));

    // activities get their own SVG row, one box each (two of ours in place of what the analysis found)
    let mut annotation: mocapseg::annotation::Annotation = serde_json::from_value(segment.clone()).unwrap();
    let n = annotation.frames;
    let wb = annotation.whole_body.as_mut().unwrap();
    wb.activities.clear();
    for (id, (start, end)) in [(0, n / 2), (n / 2, n)].into_iter().enumerate() {
        wb.activities.push(mocapseg::annotation::ActivityAnnotation {
            id: id as u32,
            start,
            end,
            start_time: start as f64 / take.frame_rate,
            end_time: end as f64 / take.frame_rate,
            label: format!("part <{id}>"),
            episodes: vec![],
            motion: None,
        });
    }
    let svg = mocapseg::write::report::timeline_svg(&take, &annotation).unwrap();
    assert_eq!(svg.matches("<rect class=\"activity\" data-body=\"whole body\"").count(), 2);
    assert!(svg.contains("<title>part &lt;1&gt;</title>"), "labels are escaped");
    assert!(svg.contains(">activities</text>"));
}

#[test]
fn a_c3d_page_has_markers_gaps_and_events() {
    let d = tmp("c3d");
    let page = d.join("pig.html");
    let o = run(bin().arg("report").arg(sample("c3dorg-s03_gait-pig.c3d")).arg("-o").arg(&page));
    assert!(o.status.success(), "{}", stderr(&o));
    let data = page_data(&std::fs::read_to_string(&page).unwrap());
    assert_eq!(data["pose"]["kind"], "markers");
    assert_eq!(data["pose"]["step"], 2, "50 Hz is shown at 25 poses a second");
    // the 3-D view draws the markers, not the model outputs (angles, forces, moments, powers), which are
    // not places and would sit at the origin, far from the walking subject
    let drawn: Vec<&str> =
        data["pose"]["names"].as_array().unwrap().iter().map(|v| v.as_str().unwrap()).collect();
    assert_eq!(drawn.len(), 77 - 28, "{drawn:?}");
    assert!(
        drawn.iter().all(|n| !["Angles", "Force", "Moment", "Power"].iter().any(|s| n.ends_with(s))),
        "{drawn:?}"
    );
    assert!(drawn.contains(&"A22:LASI") && drawn.contains(&"A22:RTOE"));
    let gaps = &data["gaps"];
    let labels = gaps["labels"].as_array().unwrap();
    assert_eq!(labels.len(), 77);
    let take = mocapseg::read::open(&sample("c3dorg-s03_gait-pig.c3d"), &Default::default()).unwrap();
    let m = take.markers.as_ref().unwrap();
    for (k, (runs, missing)) in
        gaps["intervals"].as_array().unwrap().iter().zip(gaps["missing"].as_array().unwrap()).enumerate()
    {
        let want = (0..take.frames).filter(|&f| !m.valid(f, k)).count();
        assert_eq!(missing.as_u64().unwrap() as usize, want, "marker {}", labels[k]);
        let covered: u64 =
            runs.as_array().unwrap().iter().map(|r| r[1].as_u64().unwrap() - r[0].as_u64().unwrap()).sum();
        assert_eq!(covered as usize, want);
    }
    assert!(gaps["missing"].as_array().unwrap().iter().any(|v| v.as_u64().unwrap() > 0));
    let events = data["events"].as_array().unwrap();
    assert_eq!(events.len(), 9);
    // an event at t seconds on the C3D clock is at frame t·rate − (first_frame − 1) = t·50 here
    for e in events {
        let (t, f) = (e["time"].as_f64().unwrap(), e["frame"].as_f64().unwrap());
        assert!((f - t * 50.0).abs() < 1e-3, "{e}");
    }
}

#[test]
fn batch_report_writes_a_page_per_input_and_an_index() {
    let d = tmp("batch");
    let o = run(bin()
        .arg("batch")
        .arg(sample("xia_angry_13_000.bvh"))
        .arg(sample("c3dorg-s03_gait-pig.c3d"))
        .arg("-o")
        .arg(&d)
        .args(["--to", "glb", "--report"]));
    assert!(o.status.success(), "{}", stderr(&o));
    let index = std::fs::read_to_string(d.join("index.html")).unwrap();
    // two file arguments: each output below a folder named after the argument's folder, as batch does
    for name in ["samples/xia_angry_13_000.html", "samples/c3dorg-s03_gait-pig.html"] {
        assert!(index.contains(&format!("href=\"{name}\"")), "index lacks {name}: {index}");
        let page = std::fs::read_to_string(d.join(name)).unwrap();
        assert!(page_data(&page)["annotation"]["bodies"].as_array().is_some_and(|b| !b.is_empty()));
    }
    assert_eq!(index.matches("<tr class=\"ok\">").count(), 2);
    assert!(index.contains("<td class=\"n\">140</td>"), "xia's frame count is listed");
}

#[test]
fn refusals_are_one_line() {
    let d = tmp("refuse");
    let input = sample("xia_angry_13_000.bvh");
    // a signal is not a take
    let csv = d.join("s.csv");
    std::fs::write(&csv, "a\n1\n2\n3\n").unwrap();
    let o = run(bin().arg("report").arg(&csv).arg("-o").arg(d.join("s.html")));
    assert!(!o.status.success());
    assert!(stderr(&o).contains("a report needs a take"), "{}", stderr(&o));
    assert!(!d.join("s.html").exists());
    // never over the input
    let copy = d.join("in.bvh");
    std::fs::copy(&input, &copy).unwrap();
    let o = run(bin().arg("report").arg(&copy).arg("-o").arg(&copy));
    assert!(!o.status.success());
    assert!(stderr(&o).contains("refusing to overwrite the input"), "{}", stderr(&o));
    assert_eq!(std::fs::read(&copy).unwrap(), std::fs::read(&input).unwrap());
    assert_eq!(stderr(&o).trim().lines().count(), 1);
}

/// `report --key-error D`: the page's annotation is `segment --episodes --json --key-error D`'s, every body
/// with its keys (which the page draws on the error plot; scripts/check_report.sh holds the drawing).
#[test]
fn a_key_error_page_carries_each_bodys_keys() {
    let page = tmp("keys").join("gait.html");
    let input = sample("c3dorg-s03_gait-pig.c3d");
    let o = run(bin().arg("report").arg(&input).arg("-o").arg(&page).args(["--key-error", "0.002"]));
    assert!(o.status.success(), "{}", stderr(&o));
    let data = page_data(&std::fs::read_to_string(&page).unwrap());
    let o = run(bin().arg("segment").arg(&input).args(["--episodes", "--json", "--key-error", "0.002"]));
    assert!(o.status.success(), "{}", stderr(&o));
    let segment: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(data["annotation"], segment);
    let bodies = segment["bodies"].as_array().unwrap();
    assert!(!bodies.is_empty());
    for b in bodies {
        let k = &b["keys"];
        assert!(
            k["keys"].as_u64().unwrap() >= 2 && k["error"].as_f64().unwrap() <= 0.002,
            "{}: {k}",
            b["name"]
        );
    }
}
