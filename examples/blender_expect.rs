//! Writes an annotated GLB of a real capture and the EXPECT JSON that `scripts/test_blender.py` checks it
//! against (format in that script's header), for `scripts/check_blender.sh`.
//!
//! Usage: cargo run --release --example blender_expect IN.{bvh,c3d} OUT.glb OUT.expect.json [OUT.usda]
//! (with OUT.usda, the same annotated take as USD too; the EXPECT file serves both)
//!
//! The annotation is the real analysis (`analysis::analyse_take`: newton, K = 6 per body, a codebook of 8
//! primitives, Voting Experts episodes; Plug-in Gait bodies for a C3D). What Blender must show is
//! worked out here from the Take and the annotation by the naming rules `GltfDocument::annotate`
//! documents, not read back from the file: the action names (take, then one per activity and episode
//! occurrence), the timeline markers (one per activity start and per episode start, with their kind, and
//! one per event: the file's and, for a marker take, the gait events `--gait-events` detects, which the
//! `.usda` carries in its annotation), the pose markers (every body's segment starts and its floor contacts' starts and ends,
//! on the action of its bone or of its markers' objects), the strips, the skin's joint count, one bone's world position by the Take's own
//! forward kinematics (BVH) or a few markers' positions and visibility (C3D), each at three frames.
//!
//! The analysis finds no activities yet where the activity detection is not there; then two made-up
//! ones, the halves of the take ("test activity A", "test activity B"), are added to the annotation
//! before it is written, so that the activity clips and markers are exercised either way.

use std::collections::{HashMap, HashSet};
use std::path::Path;

use mocapseg::read::{ReadOptions, open};
use mocapseg::write::gltf::{GltfOptions, write_annotated};
use serde_json::{Value, json};

use mocapseg::analysis;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (input, glb, expect_path, usda) = match args.as_slice() {
        [i, g, e] => (i, g, e, None),
        [i, g, e, u] => (i, g, e, Some(u)),
        _ => anyhow::bail!("usage: blender_expect IN.{{bvh,c3d}} OUT.glb OUT.expect.json [OUT.usda]"),
    };
    let mut take = open(Path::new(input), &ReadOptions::default())?;
    // The take's detected gait events (`--gait-events`), beside the lab's.
    let feet = mocapseg::gait::find_feet(&take);
    let gait_events = mocapseg::gait::detect(&take, &feet, &Default::default());
    let detected = mocapseg::gait::take_events(&take, &gait_events);
    take.events.extend(detected);
    // The real analysis, as `mocapseg convert --segments 6 --episodes` runs it (Plug-in Gait bodies for C3D).
    let options = analysis::Options {
        model: analysis::ModelChoice::Newton,
        solver: mocapseg::segment::Solver::K(6),
        min_len: 2,
        max_len: None,
        bodies: if take.markers.is_some() {
            analysis::BodySource::Set(mocapseg::bodies::MarkerSet::plug_in_gait())
        } else {
            analysis::BodySource::Auto
        },
        only: Vec::new(),
        exclude: Vec::new(),
        strict: false,
        solver_is_default: true,
        primitives: Some(mocapseg::understand::primitives::Quantizer::Codebook { k: 8, seed: 1 }),
        episodes: Some(mocapseg::understand::episodes::VotingExperts::default()),
        whole_body: analysis::WholeBodyEpisodes::default(),
    };
    let mut annotation = analysis::analyse_take(&take, &options)?.0;
    annotation.gait_events = mocapseg::gait::annotation(&take, &gait_events);
    if let Some(w) = annotation.whole_body.as_mut().filter(|w| w.activities.is_empty()) {
        let half = take.frames / 2;
        for (id, (start, end)) in [(0, half), (half, take.frames)].into_iter().enumerate() {
            if start < end {
                w.activities.push(mocapseg::annotation::ActivityAnnotation {
                    id: id as u32,
                    start,
                    end,
                    start_time: start as f64 / take.frame_rate,
                    end_time: end as f64 / take.frame_rate,
                    label: format!("test activity {}", ["A", "B"][id]),
                    episodes: w
                        .episodes
                        .iter()
                        .filter(|e| start <= e.start && e.start < end)
                        .map(|e| e.id)
                        .collect(),
                    motion: None,
                });
            }
        }
    }
    write_annotated(&take, Some(&annotation), Path::new(glb), &GltfOptions::default())?;
    if let Some(usda) = usda {
        let options =
            mocapseg::write::WriteOptions { annotation: Some(annotation.clone()), ..Default::default() };
        mocapseg::write::write_any(&take, Path::new(usda), &options)?;
    }

    let rate = take.frame_rate;
    let frames = take.frames;
    let round = |seconds: f64| (seconds * rate + 0.5).floor() as i64;
    let whole = annotation.whole_body.as_ref().ok_or_else(|| anyhow::anyhow!("no whole-body sequence"))?;
    let stem = Path::new(input).file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();

    // Actions and strips: one clip per activity, then per episode occurrence, a repeated name numbered
    // from #2, every name cut to 63 bytes on a character boundary before its number.
    let cut = |text: &str, bytes: usize| -> String {
        let mut end = text.len().min(bytes);
        while !text.is_char_boundary(end) {
            end -= 1;
        }
        text[..end].to_string()
    };
    let numbered = |seen: &mut HashMap<String, usize>, base: String| -> String {
        let mut name = cut(&base, 63);
        let mut n = 1;
        while seen.contains_key(&name) {
            n += 1;
            let suffix = format!(" #{n}");
            name = format!("{}{suffix}", cut(&base, 63 - suffix.len()));
        }
        seen.insert(name.clone(), 1);
        name
    };
    let mut actions = vec![stem.clone()];
    let mut strips = Vec::new();
    let mut seen: HashMap<String, usize> = HashMap::from([(stem.clone(), 1)]);
    let mut markers = Vec::new();
    let mut marker_seen = HashMap::new();
    for a in &whole.activities {
        let name = numbered(&mut seen, format!("{}:{}", a.id, a.label));
        strips.push(json!({"name": name, "frame_start": a.start, "frame_end": a.end - 1}));
        actions.push(name);
        let marker = numbered(&mut marker_seen, format!("{}:{}", a.id, a.label));
        markers.push(json!({"name": marker, "frame": a.start, "kind": "activity"}));
    }
    for e in &whole.episodes {
        let name = numbered(&mut seen, format!("{}:{}", e.id, e.label));
        strips.push(json!({"name": name, "frame_start": e.start, "frame_end": e.end - 1}));
        actions.push(name);
        let marker = numbered(&mut marker_seen, format!("{}:{}", e.id, e.label));
        markers.push(json!({"name": marker, "frame": e.start, "kind": "episode"}));
    }
    // Pose markers: every body's segment starts, `<k> <label>` (the body's name in front when the label
    // lacks it), on its bone's action (BVH) or on each of its markers' objects' actions (marker sets).
    let mut pose_markers = Vec::new();
    for body in &annotation.bodies {
        let owners: Vec<String> = match &take.skeleton {
            Some(s) if s.joints.iter().any(|j| j.name == body.name) => vec![body.name.clone()],
            Some(_) => Vec::new(),
            None => body
                .markers
                .iter()
                .filter(|m| take.markers.as_ref().is_some_and(|t| t.labels.contains(m)))
                .cloned()
                .collect(),
        };
        let mut body_seen = HashMap::new();
        for (k, g) in body.segments.iter().enumerate() {
            let label = g.label.clone().or_else(|| g.symbol.map(|s| format!("s{s}"))).unwrap_or_default();
            let name = format!("{k} {label}");
            let name = numbered(&mut body_seen, name.trim_end().to_string());
            let name =
                if name.contains(&body.name) { name } else { cut(&format!("{} {name}", body.name), 63) };
            for owner in &owners {
                pose_markers.push(json!({"owner": owner, "name": name, "frame": g.start, "kind": "segment"}));
            }
        }
        // Its contacts with the floor: `contact <n>` at each start, `lift <n>` at each end but the take's
        // last (n from 1), named by the same rule, the body's name cut first so that " <n>" always fits.
        let numbered_word = |word: &str, n: usize| -> String {
            let suffix = format!(" {n}");
            let stem = if format!("{word}{suffix}").contains(&body.name) {
                word.to_string()
            } else {
                format!("{} {word}", body.name).trim().to_string()
            };
            format!("{}{suffix}", cut(&stem, 63 - suffix.len()))
        };
        for (n, c) in body.contacts.iter().enumerate().map(|(i, c)| (i + 1, c)) {
            let mut marks = vec![("contact", c.start)];
            if c.end != frames {
                marks.push(("lift", c.end));
            }
            for (word, frame) in marks {
                let name = numbered_word(word, n);
                for owner in &owners {
                    pose_markers.push(json!({"owner": owner, "name": name, "frame": frame, "kind": word}));
                }
            }
        }
    }
    let mut names: HashSet<String> =
        markers.iter().filter_map(|m| m["name"].as_str().map(String::from)).collect();
    let mut events: Vec<_> = take.events.iter().collect();
    events.sort_by(|a, b| a.time.total_cmp(&b.time));
    let mut counts: HashMap<(&str, &str, bool), usize> = HashMap::new();
    for e in events {
        // a detected gait event is numbered apart from the lab's, and named so
        let detected = mocapseg::gait::is_detected(e);
        let n = counts.entry((&e.context, &e.label, detected)).and_modify(|n| *n += 1).or_insert(1);
        let name = format!("{} {} {n}{}", e.context, e.label, if detected { " (detected)" } else { "" });
        assert!(names.insert(name.clone()), "event name {name} repeats");
        let seconds = e.time - (take.first_frame - 1) as f64 / rate;
        markers.push(json!({"name": name, "frame": round(seconds), "kind": "event", "detected": detected}));
    }

    // Three frames: inside the first episode, inside the second, the last frame.
    let probe = [whole.episodes.first().map_or(0, |e| e.start + 1), frames / 2, frames - 1];
    let mut positions = Vec::new();
    let mut objects = Vec::new();
    let bones;
    if let Some(s) = &take.skeleton {
        bones = s.joints.len() + s.joints.iter().map(|j| j.end_sites.len()).sum::<usize>();
        // A joint far from the root, with a name no other joint has.
        let joint = (0..s.joints.len())
            .rev()
            .find(|&j| s.joints.iter().filter(|o| o.name == s.joints[j].name).count() == 1)
            .ok_or_else(|| anyhow::anyhow!("no uniquely named joint"))?;
        for &f in &probe {
            let p = s.world_positions(f)[joint];
            positions.push(json!({"node": s.joints[joint].name, "frame": f, "position": [p.x, p.y, p.z]}));
        }
    } else if let Some(m) = &take.markers {
        bones = 0;
        // The first marker with a gap at a probed frame, and two seen at every probed frame.
        let gappy = (0..m.count()).find(|&k| probe.iter().any(|&f| !m.valid(f, k)));
        let steady = (0..m.count()).filter(|&k| probe.iter().all(|&f| m.valid(f, k))).take(2);
        for k in gappy.into_iter().chain(steady) {
            objects.push(m.labels[k].clone());
            for &f in &probe {
                let p = m.position(m.index(f, k));
                let seen = m.valid(f, k) && p.iter().all(|c| c.is_finite());
                let position = if seen { json!([p[0], p[1], p[2]]) } else { Value::Null };
                positions
                    .push(json!({"node": m.labels[k], "frame": f, "position": position, "visible": seen}));
            }
        }
    } else {
        anyhow::bail!("{input}: neither skeleton nor markers");
    }

    let expect = json!({
        "schema": "mocapseg-blender-expect/1",
        "rate": rate,
        "frame_end": frames - 1,
        "bones": bones,
        "objects": objects,
        "actions": actions,
        "markers": markers,
        "pose_markers": pose_markers,
        "strips": strips,
        "positions": positions,
        "tolerance_m": 1e-4,
    });
    std::fs::write(expect_path, serde_json::to_string_pretty(&expect)? + "\n")?;
    println!(
        "{glb}: {} actions, {} markers, {} positions; {expect_path}",
        actions.len(),
        markers.len(),
        positions.len()
    );
    Ok(())
}
