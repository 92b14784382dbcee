//! `mocapseg library`: the real binary on real takes of `../shared/data`. The skeleton maps of every
//! convention there, `--base` against a build of the whole, `merge` of shards against one run, names that
//! survive a rebuild, a failed take that joins the rest, `query` by example, exports whose clips carry
//! their motions' names, and exports with sparse keys (`--key-error`).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

#[path = "support/cli.rs"]
mod cli_support;
#[path = "support/shared_data.rs"]
mod shared_data;
use cli_support::{bin, stderr, tmp};

fn build(inputs: &[PathBuf], out: &Path, extra: &[&str]) -> (std::process::Output, serde_json::Value) {
    let o = bin().args(["library", "build"]).args(inputs).arg("-o").arg(out).args(extra).output().unwrap();
    let text =
        std::fs::read_to_string(out.join("library.json")).unwrap_or_else(|e| panic!("{e}: {}", stderr(&o)));
    (o, serde_json::from_str(&text).unwrap())
}

/// The first `n` Bandai takes of each of `contents`, sorted.
fn bandai(contents: &[&str], n: usize) -> Option<Vec<PathBuf>> {
    let dir = shared_data::path("library/bandai1")?;
    let mut all: Vec<PathBuf> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().path()).collect();
    all.sort();
    let mut out = Vec::new();
    for c in contents {
        out.extend(
            all.iter()
                .filter(|p| p.file_name().unwrap().to_string_lossy().starts_with(&format!("dataset-1_{c}_")))
                .take(n)
                .cloned(),
        );
    }
    out.sort();
    Some(out)
}

fn take<'a>(lib: &'a serde_json::Value, input: &Path) -> &'a serde_json::Value {
    let s = input.to_string_lossy();
    lib["takes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|t| t["input"] == *s)
        .unwrap_or_else(|| panic!("{s} not in the library"))
}

/// The motion of every frame-range of every take, as (input, start, end) → id.
fn assignments(lib: &serde_json::Value) -> BTreeMap<(String, u64, u64), u64> {
    let mut out = BTreeMap::new();
    for t in lib["takes"].as_array().unwrap() {
        for a in t["activities"].as_array().unwrap() {
            out.insert(
                (
                    t["input"].as_str().unwrap().to_string(),
                    a["start"].as_u64().unwrap(),
                    a["end"].as_u64().unwrap(),
                ),
                a["motion"].as_u64().unwrap(),
            );
        }
    }
    out
}

#[test]
fn the_checked_in_library_schema_matches_the_types_and_holds_the_output() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/schemas/library.schema.json");
    let generated = mocapseg::library::schema_json();
    if std::env::var_os("MOCAPSEG_BLESS").is_some() {
        std::fs::write(path, &generated).unwrap();
    }
    assert!(
        std::fs::read_to_string(path).unwrap_or_default() == generated,
        "schemas/library.schema.json differs from the types; regenerate with MOCAPSEG_BLESS=1 cargo test --test library"
    );
    // every field the issue names is in the output, with its type
    let Some(files) = bandai(&["walk", "bow"], 2) else { return };
    let out = tmp("schema");
    let (o, lib) = build(&files, &out, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let m = &lib["motions"][0];
    for k in ["id", "name", "label", "takes", "seconds", "exemplar", "defined_by"] {
        assert!(!m[k].is_null(), "motion lacks {k}: {m}");
    }
    for k in ["input", "start", "end"] {
        assert!(!m["exemplar"][k].is_null());
    }
    let t = &lib["takes"][0];
    for k in ["input", "frame_rate", "frames", "status", "activities", "similar"] {
        assert!(!t[k].is_null(), "take lacks {k}");
    }
    let a = &t["activities"][0];
    for k in ["start", "end", "start_time", "end_time", "motion", "label"] {
        assert!(!a[k].is_null(), "activity lacks {k}");
    }
    // inputs kept as given; similar lists every other take (a small library), most similar first
    assert_eq!(t["input"], *files[0].to_string_lossy());
    let sims = t["similar"].as_array().unwrap();
    assert_eq!(sims.len(), files.len() - 1);
    assert!(sims.windows(2).all(|w| w[0]["score"].as_f64() >= w[1]["score"].as_f64()));
    // activities cover each take, half-open and contiguous
    for t in lib["takes"].as_array().unwrap() {
        let acts = t["activities"].as_array().unwrap();
        assert_eq!(acts[0]["start"], 0);
        assert_eq!(acts.last().unwrap()["end"], t["frames"]);
        assert!(acts.windows(2).all(|w| w[0]["end"] == w[1]["start"]));
    }
    // deserializes as the type the schema is made from
    let _: mocapseg::library::Library = serde_json::from_value(lib.clone()).unwrap();
    assert!(out.join("index.html").exists() && out.join("summaries.jsonl").exists());
}

#[test]
fn every_skeleton_and_marker_convention_maps_to_the_humanoid() {
    let Some(root) = shared_data::root_with("bvh") else { return };
    // one take per convention; `inspect` prints its map (the reader's names, no analysis needed)
    let files = [
        "bvh/cmu_01_01_mb.bvh",                         // CMU MotionBuilder
        "bvh/cmu_14_14_exercise.bvh",                   // CMU BVH 1.1 (joints named after joints)
        "bvh/20tab_mixamo_test_freebvh.bvh",            // Mixamo (mixamorig:)
        "bvh/mixamo_warrok_run.bvh",                    // Mixamo without namespace
        "bvh/mixamo_beta_walking.bvh",                  // Mixamo (Beta:)
        "bvh/cmu_10_03_daz.bvh",                        // DAZ
        "bvh/bandai1_walk_normal_002.bvh",              // Bandai Namco
        "bvh/xia_angry_13_000.bvh",                     // Xia
        "bvh/accad_Swagger.bvh",                        // ACCAD (ASF names)
        "bvh/20tab_mocapbank.bvh",                      // MotionBuilder mocapbank
        "bvh/pymo_AV_8Walk_Meredith_HVHA_Rep1.bvh",     // PyMO
        "asfamc/cmu_01_01.amc",                         // CMU ASF/AMC
        "asfamc/hdm05_bd_squat1Reps_001_120.amc",       // HDM05 ASF/AMC
        "c3d/kt_theia_C3DRotationExample.c3d",          // Theia3D segments
        "c3d/cmu_85_02.c3d",                            // plug-in gait (CMU)
        "c3d/kt_optitrack_tennis_serve.c3d",            // plug-in gait (OptiTrack)
        "c3d/hdm05_HDM_mm_01-02_03_120.c3d",            // plug-in gait (HDM05)
        "c3d/c3dorg-s03_gait-pig.c3d",                  // plug-in gait lower body (Vicon)
        "c3d/c3dorg-s26_qualisys_Capture0002.c3d",      // Qualisys words
        "c3d/c3dorg-s00_codamotion_gaitwands_1997.c3d", // Codamotion
        "c3d/c3dorg-s34_xsens_Basketball.c3d",          // Xsens
        "trc/btk_motek_ballet_reduced.trc",             // plug-in gait in TRC
    ];
    let legs = ["upper_leg_l", "upper_leg_r", "lower_leg_l", "lower_leg_r", "foot_l", "foot_r"];
    let whole =
        ["pelvis", "head", "upper_arm_l", "upper_arm_r", "lower_arm_l", "lower_arm_r", "hand_l", "hand_r"];
    for f in files {
        let path = root.join(f);
        let o = bin().arg("inspect").arg(&path).arg("--json").output().unwrap();
        assert!(o.status.success(), "{f}: {}", stderr(&o));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let map = v["humanoid"].as_object().unwrap_or_else(|| panic!("{f}: no humanoid map"));
        let parts: BTreeSet<&str> = map.values().map(|p| p.as_str().unwrap()).collect();
        let lower_body_only = f.contains("gait") || f.contains("qualisys") || f.contains("codamotion");
        let mut need: Vec<&str> =
            if lower_body_only { legs.to_vec() } else { legs.iter().chain(&whole).copied().collect() };
        if f.contains("xsens") {
            // Xsens's marker set has knee and heel markers but none on the shank
            need.retain(|p| !p.starts_with("lower_leg"));
        }
        for p in need {
            assert!(parts.contains(p), "{f}: {p} is not mapped; map: {map:?}");
        }
        // a left part never maps a right-named joint or marker, nor the other way
        for (name, part) in map {
            let n = name.to_lowercase();
            let part = part.as_str().unwrap();
            assert!(!(part.ends_with("_l") && n.contains("right")), "{f}: {name} -> {part}");
            assert!(!(part.ends_with("_r") && n.contains("left")), "{f}: {name} -> {part}");
        }
        // what is unmapped is listed, and with the mapped names makes up every joint or marker
        let names = v["joints"].as_array().or(v["markers"].as_array()).unwrap();
        assert_eq!(map.len() + v["unmapped"].as_array().unwrap().len(), names.len(), "{f}");
    }
    // the library's map of a take: its bodies (a marker body by most of its markers), in library.json
    let small: Vec<PathBuf> =
        ["bvh/mixamo_warrok_run.bvh", "bvh/accad_Swagger.bvh", "c3d/kt_optitrack_tennis_serve.c3d"]
            .iter()
            .map(|f| root.join(f))
            .collect();
    let out = tmp("maps");
    let (o, lib) = build(&small, &out, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    for input in &small {
        let t = take(&lib, input);
        let parts: BTreeSet<&str> =
            t["map"].as_object().unwrap().values().map(|v| v.as_str().unwrap()).collect();
        // only bodies that move are mapped (ACCAD's feet do not turn); automatic marker grouping may join a
        // shin to its neighbour
        let bvh = input.extension().is_some_and(|e| e == "bvh");
        let need: &[&str] = if bvh {
            &["pelvis", "pelvis_path", "upper_leg_l", "upper_leg_r", "lower_leg_l", "lower_leg_r"]
        } else {
            &["pelvis", "pelvis_path", "upper_leg_l", "upper_leg_r", "foot_l", "foot_r"]
        };
        for p in need {
            assert!(parts.contains(p), "{}: {p} is not mapped: {}", input.display(), t["map"]);
        }
    }
    // an unmappable take still joins, on its own: numbered markers
    let Some(numbered) = shared_data::path("c3d/c3dorg-s20_phasespace_noparams.c3d") else { return };
    let out2 = tmp("maps-unmapped");
    let (o, lib2) = build(&[numbered.clone(), small[0].clone()], &out2, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let t = take(&lib2, &numbered);
    assert!(!t["unmapped"].as_array().unwrap().is_empty(), "{t}");
    assert!(t["map"].as_object().unwrap().is_empty(), "{}", t["map"]);
    assert!(!t["activities"].as_array().unwrap().is_empty());
}

#[test]
fn a_library_grown_with_base_keeps_its_ids_and_agrees_with_a_whole_build() {
    let Some(files) = bandai(&["walk", "run", "bow", "bye", "walk-back"], 4) else { return };
    let first: Vec<PathBuf> = files.iter().step_by(2).cloned().collect();
    let second: Vec<PathBuf> = files.iter().skip(1).step_by(2).cloned().collect();
    let half = tmp("base-half");
    let (o, lib_half) = build(&first, &half, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let grown = tmp("base-grown");
    let (o, lib_grown) = build(&second, &grown, &["--base", half.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let whole = tmp("base-whole");
    let (o, lib_whole) = build(&files, &whole, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(lib_grown["takes"].as_array().unwrap().len(), files.len());
    // the base's takes keep their motions, and its motions their ids
    let a_half = assignments(&lib_half);
    let a_grown = assignments(&lib_grown);
    for (k, id) in &a_half {
        assert_eq!(a_grown.get(k), Some(id), "{k:?} changed its motion");
    }
    let ids_half: BTreeSet<u64> =
        lib_half["motions"].as_array().unwrap().iter().map(|m| m["id"].as_u64().unwrap()).collect();
    let ids_grown: BTreeSet<u64> =
        lib_grown["motions"].as_array().unwrap().iter().map(|m| m["id"].as_u64().unwrap()).collect();
    assert!(ids_half.is_subset(&ids_grown));
    // new motions only for what is new: fewer new motions than new clips
    let new_clips = a_grown.len() - a_half.len();
    assert!(
        ids_grown.len() - ids_half.len() < new_clips,
        "{} new motions for {new_clips} clips",
        ids_grown.len() - ids_half.len()
    );
    // against the whole build: the same clips, grouped alike (pairwise co-assignment, Rand index)
    let a_whole = assignments(&lib_whole);
    assert_eq!(a_whole.keys().collect::<Vec<_>>(), a_grown.keys().collect::<Vec<_>>());
    let keys: Vec<_> = a_whole.keys().collect();
    let (mut agree, mut pairs) = (0, 0);
    for i in 0..keys.len() {
        for j in i + 1..keys.len() {
            pairs += 1;
            agree +=
                usize::from((a_whole[keys[i]] == a_whole[keys[j]]) == (a_grown[keys[i]] == a_grown[keys[j]]));
        }
    }
    let rand = agree as f64 / pairs as f64;
    eprintln!("Rand index, grown against whole: {rand:.3} over {pairs} pairs");
    assert!(rand >= 0.85, "grown and whole builds group the clips differently: Rand index {rand:.3}");
}

#[test]
fn merging_shards_gives_the_library_of_one_run() {
    let Some(files) = bandai(&["walk", "dash", "guide"], 3) else { return };
    let single = tmp("merge-single");
    let (o, lib_single) = build(&files, &single, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s1 = tmp("merge-s1");
    let s2 = tmp("merge-s2");
    for (dir, shard) in [(&s1, "1/2"), (&s2, "2/2")] {
        let (o, _) = build(&files, dir, &["--shard", shard]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let merged = tmp("merge-out");
    let o = bin().args(["library", "merge"]).arg(&s1).arg(&s2).arg("-o").arg(&merged).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let lib_merged: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(merged.join("library.json")).unwrap()).unwrap();
    assert_eq!(lib_merged, lib_single, "merge of the shards differs from the single run");
    // the shards hold only their own takes
    let n1 = std::fs::read_to_string(s1.join("summaries.jsonl")).unwrap().lines().count();
    let n2 = std::fs::read_to_string(s2.join("summaries.jsonl")).unwrap().lines().count();
    assert_eq!((n1 + n2, n1.abs_diff(n2) <= 1), (files.len(), true));
}

#[test]
fn names_tied_to_clips_survive_a_rebuild_and_reach_the_exports() {
    let Some(files) = bandai(&["walk", "bow", "run"], 3) else { return };
    let walk = &files.iter().find(|f| f.to_string_lossy().contains("_walk_")).unwrap().clone();
    let names = tmp("names").join("names.tsv");
    std::fs::write(&names, format!("# a motion named once\nstroll\t{}:10-60\n", walk.display())).unwrap();
    let out = tmp("names-first");
    let (o, lib) = build(&files, &out, &["--names", names.to_str().unwrap(), "--to", "glb"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let named: Vec<&serde_json::Value> =
        lib["motions"].as_array().unwrap().iter().filter(|m| m["named"] == true).collect();
    assert_eq!(named.len(), 1);
    assert_eq!(named[0]["name"], "stroll");
    let id = named[0]["id"].clone();
    let t = take(&lib, walk);
    let a = t["activities"]
        .as_array()
        .unwrap()
        .iter()
        .find(|a| a["start"].as_u64() <= Some(10) && a["end"].as_u64() > Some(10))
        .unwrap();
    assert_eq!((&a["motion"], &a["label"]), (&id, &serde_json::json!("stroll")));
    // the export's clip carries the name (what Blender's NLA strips show)
    let glb = out.join(t["output"].as_str().unwrap());
    let bytes = std::fs::read(&glb).unwrap();
    let json_len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let doc: serde_json::Value = serde_json::from_slice(&bytes[20..20 + json_len]).unwrap();
    let names_in_glb: Vec<&str> =
        doc["animations"].as_array().unwrap().iter().filter_map(|a| a["name"].as_str()).collect();
    assert!(names_in_glb.contains(&"stroll"), "{names_in_glb:?}");
    // a rebuild in another order and with more takes: the name stays with the clip's motion
    let Some(more) = bandai(&["walk", "bow", "run", "bye"], 3) else { return };
    let mut reversed = more.clone();
    reversed.reverse();
    let out2 = tmp("names-rebuild");
    let (o, lib2) = build(&reversed, &out2, &["--names", names.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let t2 = take(&lib2, walk);
    let a2 = t2["activities"]
        .as_array()
        .unwrap()
        .iter()
        .find(|a| a["start"].as_u64() <= Some(10) && a["end"].as_u64() > Some(10))
        .unwrap();
    assert_eq!(a2["label"], "stroll");
    // and a --base run keeps it without the file
    let out3 = tmp("names-base");
    let extra = bandai(&["guide"], 1).unwrap();
    let (o, lib3) = build(&extra, &out3, &["--base", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(lib3["motions"].as_array().unwrap().iter().any(|m| m["name"] == "stroll" && m["id"] == id));
    let page = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(page.contains("stroll"));
}

#[test]
fn a_take_that_fails_joins_as_failed_and_the_rest_go_on() {
    let Some(mut files) = bandai(&["walk"], 2) else { return };
    let dir = tmp("failed");
    let bad = dir.join("broken.bvh");
    std::fs::write(&bad, "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0\n").unwrap();
    files.push(bad.clone());
    let out = dir.join("lib");
    let (o, lib) = build(&files, &out, &[]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let t = take(&lib, &bad);
    assert_eq!(t["status"], "failed");
    let msg = t["message"].as_str().unwrap();
    assert!(msg.contains("broken.bvh") && msg.contains("line"), "{msg}");
    assert!(!msg.contains('\n'));
    assert_eq!(lib["takes"].as_array().unwrap().iter().filter(|t| t["status"] == "ok").count(), 2);
    assert!(stderr(&o).contains("broken.bvh"));
}

#[test]
fn query_by_example_finds_the_clip_itself_first() {
    let Some(files) = bandai(&["walk", "bow", "kick", "walk-left"], 2) else { return };
    let out = tmp("query");
    let (o, lib) = build(&files, &out, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    // the longest activity of the second take, asked for by its frames
    let t = &lib["takes"][1];
    let a = t["activities"]
        .as_array()
        .unwrap()
        .iter()
        .max_by_key(|a| a["end"].as_u64().unwrap() - a["start"].as_u64().unwrap())
        .unwrap();
    let like = format!("{}:{}-{}", t["input"].as_str().unwrap(), a["start"], a["end"]);
    let o = bin().args(["library", "query"]).arg(&out).args(["--like", &like, "--json"]).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let clips = v["clips"].as_array().unwrap();
    assert!(!clips.is_empty());
    assert_eq!(clips[0]["motion"], a["motion"], "{v}");
    assert!(clips.windows(2).all(|w| w[0]["score"].as_f64() >= w[1]["score"].as_f64()));
    // a range past the take is an error naming the file; a bad range a usage error
    let o = bin()
        .args(["library", "query"])
        .arg(&out)
        .args(["--like", &format!("{}:900000-900010", t["input"].as_str().unwrap())])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("outside the take"), "{}", stderr(&o));
    let o = bin()
        .args(["library", "query"])
        .arg(&out)
        .args(["--like", &format!("{}:50-10", t["input"].as_str().unwrap())])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

#[test]
fn a_library_folder_that_is_not_one_is_refused_in_one_line() {
    let dir = tmp("not-a-library");
    std::fs::write(dir.join("library.json"), "{\"version\": 1, \"motions\": 3}").unwrap();
    let o = bin().args(["library", "query"]).arg(&dir).args(["--like", "x.bvh"]).output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(e.contains("library.json") && e.contains("line 1"), "{e}");
    assert_eq!(e.trim().lines().count(), 1, "{e}");
    let names = dir.join("names.tsv");
    std::fs::write(&names, "no tab here\n").unwrap();
    let o = bin()
        .args(["library", "build", "samples", "-o"])
        .arg(dir.join("x"))
        .arg("--names")
        .arg(&names)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("names.tsv: line 1: expected NAME<TAB>INPUT"), "{}", stderr(&o));
}

#[test]
fn c3d_marker_groups_are_named_after_what_they_hold() {
    // a Plug-in Gait take that ships with the project: automatic groups take their part's name
    let input = cli_support::sample("kt_optitrack_tennis_serve.c3d");
    let o = bin().arg("segment").arg(&input).arg("--json").output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let names: Vec<&str> =
        v["bodies"].as_array().unwrap().iter().map(|b| b["name"].as_str().unwrap()).collect();
    assert!(names.iter().all(|n| !n.starts_with("group")), "{names:?}");
    for want in ["pelvis", "left thigh", "right thigh", "head"] {
        assert!(names.iter().any(|n| n.starts_with(want)), "no body named {want}: {names:?}");
    }
    // each named body holds markers of that part (its name is what most of its markers say)
    for b in v["bodies"].as_array().unwrap() {
        let name = b["name"].as_str().unwrap();
        if name == "left thigh" {
            let markers: Vec<&str> =
                b["markers"].as_array().unwrap().iter().map(|m| m.as_str().unwrap()).collect();
            assert!(markers.iter().any(|m| m.ends_with("LTHI") || m.ends_with("LKNE")), "{markers:?}");
        }
    }
    // where the names say nothing, the markers name the group: numbered markers
    let Some(numbered) = shared_data::path("c3d/c3dorg-s20_phasespace_noparams.c3d") else { return };
    let o = bin().arg("segment").arg(&numbered).arg("--json").output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let names: Vec<&str> =
        v["bodies"].as_array().unwrap().iter().map(|b| b["name"].as_str().unwrap()).collect();
    assert!(names.iter().any(|n| n.starts_with('M') && n.contains('+')), "{names:?}");
}

#[test]
fn fill_gaps_fills_a_marker_take_before_its_summary_and_flags_it_in_the_export() {
    let Some(c3d) = shared_data::path("c3d/c3dorg-s00_codamotion_gaitwands_1997.c3d") else { return };
    let bvh = PathBuf::from("samples/xia_angry_13_000.bvh");
    let filled_stretches = |dir: &Path| -> usize {
        let lib: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("library.json")).unwrap()).unwrap();
        let out = take(&lib, &c3d)["output"].as_str().unwrap().to_string();
        let doc: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join(out)).unwrap()).unwrap();
        doc["animations"][0]["extras"]["mocapseg"]["filled"]
            .as_array()
            .map(|m| m.iter().map(|x| x["stretches"].as_array().map_or(0, Vec::len)).sum())
            .unwrap_or(0)
    };
    let dir = tmp("library-fill");
    let plain = dir.join("plain");
    let (o, _) = build(&[c3d.clone(), bvh.clone()], &plain, &["--to", "gltf"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(filled_stretches(&plain), 0, "nothing is filled without --fill-gaps");
    let filled = dir.join("filled");
    let (o, lib) = build(&[c3d.clone(), bvh.clone()], &filled, &["--to", "gltf", "--fill-gaps"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(filled_stretches(&filled) > 0, "the export lists no filled stretch");
    // the skeleton take beside it is analysed and exported as it is
    assert_eq!(take(&lib, &bvh)["status"], "ok");
    // --max-gap without --fill-gaps is a usage error
    let o = bin()
        .args(["library", "build"])
        .arg(&bvh)
        .arg("-o")
        .arg(dir.join("x"))
        .args(["--max-gap", "0.2"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--max-gap applies to --fill-gaps"), "{}", stderr(&o));
}

/// The keys of a GLB's first animation (its samplers' input counts).
fn glb_keys(path: &Path) -> u64 {
    let bytes = std::fs::read(path).unwrap();
    let json_len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let doc: serde_json::Value = serde_json::from_slice(&bytes[20..20 + json_len]).unwrap();
    let anim = &doc["animations"][0];
    anim["samplers"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| doc["accessors"][s["input"].as_u64().unwrap() as usize]["count"].as_u64().unwrap())
        .sum()
}

/// The time samples of the `.usda` attribute `name` (its `NAME.timeSamples = {` block's lines).
fn usda_samples(path: &Path, name: &str) -> usize {
    let text = std::fs::read_to_string(path).unwrap();
    let block = text.split(&format!("{name}.timeSamples = {{")).nth(1).unwrap_or_else(|| panic!("{name}"));
    block
        .split('}')
        .next()
        .unwrap()
        .lines()
        .filter(|l| l.trim_start().starts_with(|c: char| c.is_ascii_digit()))
        .count()
}

#[test]
fn exports_take_sparse_keys_with_key_error() {
    let files =
        vec![cli_support::sample("xia_angry_13_000.bvh"), cli_support::sample("c3dorg-s03_gait-pig.c3d")];
    for (to, extra) in [("glb", "0.005"), ("usda", "0.005")] {
        let dense_dir = tmp(&format!("keys-dense-{to}"));
        let (o, lib) = build(&files, &dense_dir, &["--to", to]);
        assert!(o.status.success(), "{}", stderr(&o));
        let sparse_dir = tmp(&format!("keys-sparse-{to}"));
        let (o, sparse_lib) = build(&files, &sparse_dir, &["--to", to, "--key-error", extra]);
        assert!(o.status.success(), "{}", stderr(&o));
        for f in &files {
            let dense = dense_dir.join(take(&lib, f)["output"].as_str().unwrap());
            let sparse = sparse_dir.join(take(&sparse_lib, f)["output"].as_str().unwrap());
            if to == "glb" {
                let (d, s) = (glb_keys(&dense), glb_keys(&sparse));
                assert!(s < d, "{}: {s} keys against {d}", f.display());
            } else {
                let attr = if f.extension().unwrap() == "bvh" { "rotations" } else { "points" };
                let (d, s) = (usda_samples(&dense, attr), usda_samples(&sparse, attr));
                assert!(s < d, "{}: {s} {attr} samples against {d}", f.display());
            }
        }
    }
    // without --to there is nothing to key: a usage error, before any work
    let out = tmp("keys-no-to");
    let o = bin()
        .args(["library", "build"])
        .args(&files)
        .arg("-o")
        .arg(&out)
        .args(["--key-error", "0.001"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--key-error") && stderr(&o).contains("--to"), "{}", stderr(&o));
    assert!(!out.join("library.json").exists());
}
