//! `--fill-gaps` (`mocapseg::fill`) on real takes: gaps blanked where the truth is known are filled within
//! an error bound, beside linear interpolation on the same gaps; and filled samples are flagged in every
//! output (C3D residual 0, the annotation in glTF, USD and `segment --json`), while without the option
//! nothing changes.

#[path = "support/cli.rs"]
mod cli_support;
#[path = "support/shared_data.rs"]
mod shared_data;

use cli_support::{bin, sample, tmp};
use mocapseg::Take;
use mocapseg::read::{ReadOptions, open};
use serde_json::Value;

/// The held-out takes of the bound (fill.rs's constants were chosen on c3dorg-s03_gait-pig and cmu_85_02).
const TAKES: &[&str] = &[
    "c3d/c3dorg-s00_codamotion_gaitwands_1997.c3d",
    "c3d/c3dorg-s00_motionanalysis_Walk1.c3d",
    "c3d/c3dorg-s26_qualisys_Capture0002.c3d",
    "c3d/hdm05_HDM_mm_01-02_03_120.c3d",
    "c3d/kt_optitrack_tennis_serve.c3d",
];

/// A small seeded generator (no crate needed for a test's choices).
struct Lcg(u64);
impl Lcg {
    fn below(&mut self, n: usize) -> usize {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((self.0 >> 33) as usize) % n.max(1)
    }
}

fn seen(take: &Take, f: usize, m: usize) -> bool {
    let k = take.markers.as_ref().unwrap();
    let p = k.position(k.index(f, m));
    k.valid(f, m) && p != [0.0; 3]
}

/// Up to `count` gaps `(marker, start)` of `len` frames, each in a stretch its marker was seen from 2 frames
/// before to 2 after, far apart in time, in markers seen in most frames.
fn choose(take: &Take, len: usize, count: usize, seed: u64) -> Vec<(usize, usize)> {
    let n = take.markers.as_ref().unwrap().count();
    let outputs = mocapseg::bodies::model_outputs(take);
    let markers: Vec<usize> = (0..n)
        .filter(|&m| !outputs.get(m).copied().unwrap_or(false))
        .filter(|&m| (0..take.frames).filter(|&f| seen(take, f, m)).count() * 2 >= take.frames)
        .collect();
    let mut rng = Lcg(seed);
    let mut out: Vec<(usize, usize)> = Vec::new();
    for _ in 0..count * 50 {
        if out.len() == count || take.frames < len + 8 {
            break;
        }
        let m = markers[rng.below(markers.len())];
        let a = 2 + rng.below(take.frames - len - 4);
        if !(a - 2..a + len + 2).all(|f| seen(take, f, m)) {
            continue;
        }
        if out.iter().any(|&(_, b)| a < b + 2 * len && b < a + 2 * len) {
            continue;
        }
        out.push((m, a));
    }
    out
}

#[test]
fn blanked_half_second_gaps_in_real_takes_are_filled_within_the_bound() {
    let Some(root) = shared_data::root_with("c3d") else { return };
    let (mut sq, mut sq_linear, mut count, mut worst) = (0.0f64, 0.0f64, 0usize, 0.0f64);
    let mut gaps = 0;
    for (t, rel) in TAKES.iter().enumerate() {
        let truth = open(&root.join(rel), &ReadOptions::default()).expect("reads");
        let len = (0.5 * truth.frame_rate).round() as usize;
        let chosen = choose(&truth, len, 6, 24 + t as u64);
        assert!(!chosen.is_empty(), "{rel}: no complete stretch for a gap");
        let mut take = truth.clone();
        let n = take.markers.as_ref().unwrap().count();
        {
            let s = take.markers.as_mut().unwrap().float_mut();
            for &(m, a) in &chosen {
                for f in a..a + len {
                    s.positions[f * n + m] = [f32::NAN; 3];
                    s.residuals[f * n + m] = -1.0;
                }
            }
        }
        let blanked = take.clone();
        let report =
            mocapseg::fill::fill_gaps(&mut take, mocapseg::fill::DEFAULT_MAX_GAP + 0.5 / truth.frame_rate);
        let (tk, bk, ok) = (
            truth.markers.as_ref().unwrap(),
            blanked.markers.as_ref().unwrap(),
            take.markers.as_ref().unwrap(),
        );
        // only what the report lists changed, and every change is flagged residual 0
        let listed =
            |f: usize, m: usize| report.filled.iter().any(|s| s.marker == m && (s.start..s.end).contains(&f));
        for f in 0..take.frames {
            for m in 0..n {
                let i = ok.index(f, m);
                if listed(f, m) {
                    assert_eq!(ok.residual(i), 0.0, "{rel}: filled sample {f}/{m} not flagged");
                } else {
                    assert_eq!(ok.residual(i).to_bits(), bk.residual(i).to_bits(), "{rel}: {f}/{m} changed");
                }
            }
        }
        for &(m, a) in &chosen {
            let stretch = report.filled.iter().find(|s| s.marker == m && s.start == a);
            let stretch =
                stretch.unwrap_or_else(|| panic!("{rel}: the gap of marker {m} at {a} was not filled"));
            assert_eq!(stretch.end, a + len);
            gaps += 1;
            let at = |k: &mocapseg::take::Markers, f: usize| k.position(k.index(f, m)).map(|c| c as f64);
            let (p0, p1) = (at(tk, a - 1), at(tk, a + len));
            for f in a..a + len {
                let (got, want) = (at(ok, f), at(tk, f));
                let e = (0..3).map(|c| (got[c] - want[c]).powi(2)).sum::<f64>();
                let w = (f + 1 - a) as f64 / (len + 1) as f64;
                let lin = (0..3).map(|c| (p0[c] + (p1[c] - p0[c]) * w - want[c]).powi(2)).sum::<f64>();
                sq += e;
                sq_linear += lin;
                count += 1;
                worst = worst.max(e.sqrt());
            }
        }
    }
    let rms = (sq / count as f64).sqrt();
    let rms_linear = (sq_linear / count as f64).sqrt();
    eprintln!(
        "{gaps} gaps of 0.5 s: RMS {rms:.4} m, worst {worst:.4} m; linear interpolation RMS {rms_linear:.4} m"
    );
    assert!(gaps >= 15, "only {gaps} gaps were placed");
    assert!(rms <= 0.02, "RMS {rms} m over the blanked gaps");
    assert!(rms <= 0.5 * rms_linear, "RMS {rms} m is not half linear interpolation's {rms_linear} m");
}

/// The JSON chunk of a GLB.
fn glb_json(path: &std::path::Path) -> Value {
    let glb = std::fs::read(path).unwrap();
    let len = u32::from_le_bytes(glb[12..16].try_into().unwrap()) as usize;
    serde_json::from_slice(&glb[20..20 + len]).unwrap()
}

/// The `filled` list of an annotation document, as (marker, start, end, method).
fn filled_list(doc: &Value) -> Vec<(String, u64, u64, String)> {
    let mut out = Vec::new();
    for fm in doc["filled"].as_array().cloned().unwrap_or_default() {
        for s in fm["stretches"].as_array().unwrap() {
            out.push((
                fm["marker"].as_str().unwrap().to_string(),
                s["start"].as_u64().unwrap(),
                s["end"].as_u64().unwrap(),
                s["method"].as_str().unwrap().to_string(),
            ));
        }
    }
    out
}

fn run(args: &[&std::ffi::OsStr]) {
    let o = bin().args(args).output().unwrap();
    assert!(o.status.success(), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn filled_samples_are_flagged_in_every_output_and_nothing_changes_by_default() {
    let d = tmp("flags");
    let input = sample("c3dorg-s03_gait-pig.c3d");
    let source = open(&input, &ReadOptions::default()).unwrap();
    let i = input.as_os_str();
    let out = |name: &str| d.join(name);
    for name in ["f.c3d", "f.glb", "f.usda"] {
        run(&[
            std::ffi::OsStr::new("convert"),
            i,
            "-o".as_ref(),
            out(name).as_os_str(),
            "--fill-gaps".as_ref(),
        ]);
    }
    run(&[std::ffi::OsStr::new("convert"), i, "-o".as_ref(), out("plain.c3d").as_os_str()]);

    // the glTF's annotation lists the filled stretches: the reference the others are held to
    let json = glb_json(&out("f.glb"));
    let doc = &json["animations"][0]["extras"]["mocapseg"];
    let listed = filled_list(doc);
    assert!(!listed.is_empty(), "the sample's short gaps were not listed as filled");
    assert!(listed.iter().all(|l| l.3 == "rigid" || l.3 == "curve"), "{listed:?}");

    // C3D: each listed sample is present with residual 0; each other sample as it was
    let filled = open(&out("f.c3d"), &ReadOptions::default()).unwrap();
    let (fk, sk) = (filled.markers.as_ref().unwrap(), source.markers.as_ref().unwrap());
    let index = |label: &str| sk.labels.iter().position(|l| l == label).unwrap();
    let mut flagged = 0;
    for (label, start, end, _) in &listed {
        let m = index(label);
        for f in *start as usize..*end as usize {
            assert!(!sk.valid(f, m), "{label} {f} was measured, yet listed as filled");
            assert!(fk.valid(f, m) && fk.residual(fk.index(f, m)) == 0.0, "{label} {f}: not flagged");
            flagged += 1;
        }
    }
    let gaps_before = (0..source.frames * sk.count()).filter(|&k| sk.residual(k) < 0.0).count();
    let gaps_after = (0..filled.frames * fk.count()).filter(|&k| fk.residual(k) < 0.0).count();
    assert_eq!(gaps_before - gaps_after, flagged, "the C3D filled samples the annotation does not list");

    // USD: the same list in the layer's annotation
    let usda = std::fs::read_to_string(out("f.usda")).unwrap();
    let line = usda.lines().find(|l| l.trim_start().starts_with("string annotation = ")).expect("annotation");
    let text: String =
        serde_json::from_str(line.trim_start().trim_start_matches("string annotation = ")).unwrap();
    let usd_doc: Value = serde_json::from_str(&text).unwrap();
    assert_eq!(filled_list(&usd_doc), listed);

    // segment --json: the same list
    let o = bin().arg("segment").args([i, "--fill-gaps".as_ref(), "--json".as_ref()]).output().unwrap();
    assert!(o.status.success());
    let seg: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(filled_list(&seg), listed);

    // by default nothing is filled: the gaps are the source's, and no annotation lists fills
    let plain = open(&out("plain.c3d"), &ReadOptions::default()).unwrap();
    let pk = plain.markers.as_ref().unwrap();
    let plain_gaps = (0..plain.frames * pk.count()).filter(|&k| pk.residual(k) < 0.0).count();
    assert_eq!(plain_gaps, gaps_before);
    let o = bin().arg("segment").arg(i).arg("--json").output().unwrap();
    let seg: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(seg.get("filled").is_none());
}

/// Missing samples of a C3D file.
fn missing(path: &std::path::Path) -> usize {
    let t = open(path, &ReadOptions::default()).unwrap();
    let k = t.markers.as_ref().unwrap();
    (0..t.frames * k.count()).filter(|&i| k.residual(i) < 0.0).count()
}

#[test]
fn batch_fills_marker_files_and_a_run_without_the_option_redoes_them() {
    let d = tmp("batch");
    let input = sample("c3dorg-s03_gait-pig.c3d");
    let out = d.join("o");
    let batch = |fill: bool| {
        let mut c = bin();
        c.arg("batch")
            .arg(&input)
            .arg(sample("xia_angry_13_000.bvh"))
            .arg("-o")
            .arg(&out)
            .args(["--to", "c3d"]);
        if fill {
            c.arg("--fill-gaps");
        }
        let o = c.output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    // files given one by one keep their parent folder under the output
    let written = out.join("samples").join("c3dorg-s03_gait-pig.c3d");
    batch(true);
    let (before, filled) = (missing(&input), missing(&written));
    assert!(filled < before, "batch --fill-gaps filled nothing: {filled} of {before} missing");
    assert!(out.join("samples/xia_angry_13_000.c3d").exists(), "the skeleton file was not converted");
    // the manifest knows the outputs were filled: without the option they are redone, with their gaps
    batch(false);
    assert_eq!(missing(&written), before);
}
