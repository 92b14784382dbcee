//! `mocapseg batch` as a render farm meets it: the real binary on libraries built from the shipped samples.
//! Collisions, resume, interruption by real signals, statuses, one-line refusals, progress lines and the
//! shards of simulated scheduler array tasks.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

#[path = "support/cli.rs"]
mod cli_support;
use cli_support::tmp;

fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_mocapseg"));
    for var in SCHEDULER_VARS {
        c.env_remove(var);
    }
    c
}

const SCHEDULER_VARS: [&str; 4] =
    ["SLURM_ARRAY_TASK_ID", "JOB_COMPLETION_INDEX", "AWS_BATCH_JOB_ARRAY_INDEX", "SGE_TASK_ID"];

fn sample(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("samples").join(name)
}

fn shared(name: &str) -> Option<PathBuf> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data/c3d").join(name);
    p.exists().then_some(p)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn batch(lib: &Path, out: &Path, extra: &[&str]) -> Output {
    bin().arg("batch").arg(lib).arg("-o").arg(out).arg("--json").args(extra).output().unwrap()
}

/// The `--json` reports by input file name.
fn reports(o: &Output) -> BTreeMap<String, serde_json::Value> {
    let v: serde_json::Value =
        serde_json::from_slice(&o.stdout).unwrap_or_else(|e| panic!("{e}: {}", stderr(o)));
    v.as_array()
        .unwrap()
        .iter()
        .map(|r| {
            let name =
                Path::new(r["input"].as_str().unwrap()).file_name().unwrap().to_string_lossy().into_owned();
            (name, r.clone())
        })
        .collect()
}

/// A small valid BVH: the sample's hierarchy and its first `frames` motion rows.
fn small_bvh(frames: usize) -> String {
    let text = std::fs::read_to_string(sample("xia_angry_13_000.bvh")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let at = lines.iter().position(|l| l.trim_start().starts_with("Frames:")).unwrap();
    let mut out: Vec<String> = lines[..at].iter().map(|s| s.to_string()).collect();
    out.push(format!("Frames: {frames}"));
    out.push(lines[at + 1].to_string());
    out.extend(lines[at + 2..at + 2 + frames].iter().map(|s| s.to_string()));
    out.join("\n") + "\n"
}

/// Whether a GLB file is whole: its header's length is the file's length, its JSON chunk parses.
fn whole_glb(path: &Path) -> bool {
    let b = std::fs::read(path).unwrap();
    if b.len() < 20 || &b[..4] != b"glTF" {
        return false;
    }
    let len = u32::from_le_bytes(b[8..12].try_into().unwrap()) as usize;
    let json = u32::from_le_bytes(b[12..16].try_into().unwrap()) as usize;
    len == b.len() && serde_json::from_slice::<serde_json::Value>(&b[20..20 + json.min(b.len() - 20)]).is_ok()
}

#[test]
fn colliding_outputs_keep_both_with_the_input_extension() {
    let d = tmp("collide");
    let lib = d.join("lib");
    std::fs::create_dir_all(&lib).unwrap();
    std::fs::copy(sample("xia_angry_13_000.bvh"), lib.join("nan.bvh")).unwrap();
    std::fs::copy(sample("c3dorg-s03_gait-pig.c3d"), lib.join("nan.c3d")).unwrap();
    std::fs::write(lib.join("solo.bvh"), small_bvh(10)).unwrap();
    let out = d.join("out");
    let o = batch(&lib, &out, &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let r = reports(&o);
    assert_eq!(r.len(), 3);
    assert!(whole_glb(&out.join("nan.bvh.glb")) && whole_glb(&out.join("nan.c3d.glb")));
    assert!(whole_glb(&out.join("solo.glb")), "a file without a collision keeps the plain name");
    assert!(!out.join("nan.glb").exists());
    assert_eq!(r["nan.bvh"]["output"].as_str().unwrap(), out.join("nan.bvh.glb").to_str().unwrap());
}

#[test]
fn a_rerun_skips_what_is_done_with_the_same_options_and_force_redoes_it() {
    let d = tmp("resume");
    let lib = d.join("lib");
    std::fs::create_dir_all(&lib).unwrap();
    std::fs::write(lib.join("a.bvh"), small_bvh(20)).unwrap();
    std::fs::write(lib.join("b.bvh"), small_bvh(30)).unwrap();
    let out = d.join("out");
    let status = |o: &Output| -> Vec<String> {
        reports(o).values().map(|r| r["status"].as_str().unwrap().to_string()).collect()
    };
    let o = batch(&lib, &out, &["--to", "bvh"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(status(&o), ["ok", "ok"]);
    assert!(out.join("mocapseg-manifest.jsonl").exists());
    let before = std::fs::metadata(out.join("a.bvh")).unwrap().modified().unwrap();

    let o = batch(&lib, &out, &["--to", "bvh"]);
    assert_eq!(status(&o), ["skipped", "skipped"], "{}", stderr(&o));
    assert!(stderr(&o).contains("2 skipped"), "{}", stderr(&o));
    assert_eq!(std::fs::metadata(out.join("a.bvh")).unwrap().modified().unwrap(), before, "rewritten");

    // an input changed after its output: redone; the other still skipped
    std::thread::sleep(Duration::from_millis(20));
    std::fs::write(lib.join("a.bvh"), small_bvh(25)).unwrap();
    let o = batch(&lib, &out, &["--to", "bvh"]);
    assert_eq!(status(&o), ["ok", "skipped"], "{}", stderr(&o));

    // other options: redone
    let o = batch(&lib, &out, &["--to", "bvh", "--scale", "2"]);
    assert_eq!(status(&o), ["ok", "ok"], "{}", stderr(&o));
    // a deleted output: redone
    std::fs::remove_file(out.join("b.bvh")).unwrap();
    let o = batch(&lib, &out, &["--to", "bvh", "--scale", "2"]);
    assert_eq!(status(&o), ["skipped", "ok"], "{}", stderr(&o));
    // --force: everything redone
    let o = batch(&lib, &out, &["--to", "bvh", "--scale", "2", "--force"]);
    assert_eq!(status(&o), ["ok", "ok"], "{}", stderr(&o));
}

/// A process id that no longer runs: a child that has exited.
fn dead_pid() -> u32 {
    let mut c = Command::new("true").spawn().unwrap();
    let pid = c.id();
    c.wait().unwrap();
    pid
}

/// The killed run and its rerun: with the analysis, so that each file takes long enough (tenths of a
/// second) for the signal to land mid-run on an idle machine; plain conversion of 40 small files can
/// finish first.
const RUN: &[&str] = &["--jobs", "2", "--episodes"];

fn kill_mid_run(signal: &str) {
    use std::os::unix::process::ExitStatusExt;
    let d = tmp(&format!("kill-{signal}"));
    let lib = d.join("lib");
    std::fs::create_dir_all(&lib).unwrap();
    let n = 40;
    for k in 0..n {
        std::fs::copy(sample("pymo_AV_8Walk_Meredith_HVHA_Rep1.bvh"), lib.join(format!("take{k:02}.bvh")))
            .unwrap();
    }
    let out = d.join("out");
    let manifest = out.join("mocapseg-manifest.jsonl");
    let mut cmd = bin();
    cmd.arg("batch").arg(&lib).arg("-o").arg(&out).args(RUN).stdout(Stdio::null()).stderr(Stdio::null());
    // SIGINT as a terminal delivers it: a test run started in the background inherits it ignored.
    // SAFETY: signal() is async-signal-safe, and nothing else runs between fork and exec.
    unsafe {
        use std::os::unix::process::CommandExt;
        cmd.pre_exec(|| {
            libc::signal(libc::SIGINT, libc::SIG_DFL);
            Ok(())
        });
    }
    let mut child = cmd.spawn().unwrap();
    // wait until a few files are done, then interrupt the run in the middle of the rest
    let t0 = Instant::now();
    while std::fs::read_to_string(&manifest).map(|m| m.lines().count()).unwrap_or(0) < 3 {
        assert!(t0.elapsed() < Duration::from_secs(120), "the run never got going");
        assert!(child.try_wait().unwrap().is_none(), "the run ended before it was interrupted");
        std::thread::sleep(Duration::from_millis(5));
    }
    if signal == "KILL" {
        child.kill().unwrap();
    } else {
        let s = Command::new("kill").args(["-s", signal, &child.id().to_string()]).status().unwrap();
        assert!(s.success());
    }
    let status = child.wait().unwrap();
    let done = std::fs::read_to_string(&manifest).unwrap().lines().count();
    assert!(status.signal().is_some(), "{signal}: the run was not interrupted ({status:?}, {done} done)");
    assert!(done < n, "{signal}: the run finished before the signal");
    // no partial file under a final name
    let finals: Vec<PathBuf> = std::fs::read_dir(&out)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "glb"))
        .collect();
    for f in &finals {
        assert!(whole_glb(f), "{signal}: {} is not a whole GLB", f.display());
    }
    // leftovers of dead runs beside this run's outputs are removed; other names are not this run's
    let dead = dead_pid();
    let stale = out.join(format!(".take00.glb.{dead}.7.tmp"));
    let foreign = out.join(format!(".notours.glb.{dead}.0.tmp"));
    std::fs::write(&stale, b"partial").unwrap();
    std::fs::write(&foreign, b"partial").unwrap();

    let o = batch(&lib, &out, RUN);
    assert_eq!(o.status.code(), Some(0), "{signal}: {}", stderr(&o));
    assert!(stderr(&o).contains("removed"), "{}", stderr(&o));
    let r = reports(&o);
    assert_eq!(r.len(), n);
    let skipped = r.values().filter(|r| r["status"] == "skipped").count();
    assert!(skipped >= 3 && skipped < n, "{signal}: {skipped} skipped");
    assert!(r.values().all(|r| r["status"] == "ok" || r["status"] == "skipped"));
    for k in 0..n {
        assert!(whole_glb(&out.join(format!("take{k:02}.glb"))), "{signal}: take{k:02}");
    }
    let temps: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp"))
        .collect();
    assert_eq!(temps, [foreign.file_name().unwrap().to_string_lossy().into_owned()], "{signal}");
}

#[test]
fn sigint_leaves_no_partial_output_and_the_next_run_resumes() {
    kill_mid_run("INT");
}

#[test]
fn sigterm_leaves_no_partial_output_and_the_next_run_resumes() {
    kill_mid_run("TERM");
}

#[test]
fn sigkill_leaves_no_partial_output_and_the_next_run_resumes() {
    kill_mid_run("KILL");
}

#[test]
fn statuses_say_what_became_of_each_file_and_strict_fails_them() {
    let d = tmp("status");
    let lib = d.join("lib");
    std::fs::create_dir_all(&lib).unwrap();
    let pig = std::fs::read(sample("c3dorg-s03_gait-pig.c3d")).unwrap();
    std::fs::write(lib.join("cut.c3d"), &pig[..100_000]).unwrap();
    let mut flipped = pig.clone();
    flipped[0] ^= 0xff;
    std::fs::write(lib.join("flipped.c3d"), &flipped).unwrap();
    std::fs::write(lib.join("good.bvh"), small_bvh(40)).unwrap();
    let theia = shared("kt_theia_C3DRotationExample.c3d");
    let simi = shared("c3dorg-s16_simi_basketball.c3d");
    for p in theia.iter().chain(&simi) {
        std::fs::copy(p, lib.join(p.file_name().unwrap())).unwrap();
    }
    let out = d.join("out");
    let o = batch(&lib, &out, &[]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    let r = reports(&o);
    assert_eq!(r["good.bvh"]["status"], "ok");
    assert_eq!(r["good.bvh"]["ok"], true);
    // a truncated input: partial, with the warning's text
    let cut = &r["cut.c3d"];
    assert_eq!(cut["status"], "partial", "{cut}");
    assert_eq!(cut["ok"], true, "written: ok means an output exists, status says how good it is");
    let w: Vec<&str> = cut["warnings"].as_array().unwrap().iter().map(|w| w.as_str().unwrap()).collect();
    assert!(w.iter().any(|w| w.contains("cut.c3d") && w.contains("51 of 142 frames")), "{w:?}");
    assert!(whole_glb(&out.join("cut.glb")));
    // a header that points at no parameter section: refused in one line naming the cause
    let f = &r["flipped.c3d"];
    assert_eq!(f["status"], "failed");
    assert_eq!(f["ok"], false);
    assert!(f["message"].as_str().unwrap().contains("parameter section cannot be found"), "{f}");
    let lines: Vec<&str> = err.lines().filter(|l| l.contains("flipped.c3d")).collect();
    assert_eq!(lines.len(), 1, "{err}");
    assert!(!out.join("flipped.glb").exists());
    // the manifest carries the same texts
    let manifest = std::fs::read_to_string(out.join("mocapseg-manifest.jsonl")).unwrap();
    assert!(
        manifest.lines().any(|l| l.contains("\"partial\"") && l.contains("51 of 142 frames")),
        "{manifest}"
    );
    // progress without a terminal: one line per file, then the summary
    assert!(err.contains(&format!("batch: ok {}", lib.join("good.bvh").display())), "{err}");
    let last = err.lines().last().unwrap();
    let files = 3 + theia.iter().count() + simi.iter().count();
    let count = |s: &str| r.values().filter(|x| x["status"] == s).count();
    assert!(
        last.starts_with(&format!("mocapseg: batch: {files} files, {} ok, 1 partial, ", count("ok"))),
        "{last}"
    );
    assert!(
        last.contains(&format!("{} empty, 1 failed", count("empty"))) && last.ends_with("MB/s"),
        "{last}"
    );
    if theia.is_some() {
        // rotations only (Theia): an animation since the reader reads C3D rotations; empty, with the
        // reason, where it cannot
        let t = &r["kt_theia_C3DRotationExample.c3d"];
        assert!(t["status"] == "ok" || t["status"] == "empty" && t["message"].is_string(), "{t}");
    }
    if simi.is_some() {
        let s = &r["c3dorg-s16_simi_basketball.c3d"];
        assert_eq!(s["status"], "empty", "{s}");
        let warnings = s["warnings"].to_string();
        assert!(warnings.contains("--ignore-residual"), "{warnings}");
        // read in spite of the residual flags: motion, and a warning that says so
        let o = batch(&lib.join("c3dorg-s16_simi_basketball.c3d"), &d.join("simi"), &["--ignore-residual"]);
        let r = reports(&o);
        let s = &r["c3dorg-s16_simi_basketball.c3d"];
        assert_eq!(s["status"], "ok", "{s}");
        assert!(s["warnings"].to_string().contains("read as valid points"), "{s}");
    }
    // --strict: partial, empty and warnings are failures, and nothing is written for them
    let strict = d.join("strict");
    let o = batch(&lib, &strict, &["--strict"]);
    assert_eq!(o.status.code(), Some(1));
    let plain = r;
    let r = reports(&o);
    assert_eq!(r["good.bvh"]["status"], "ok");
    assert_eq!(r["cut.c3d"]["status"], "failed");
    assert!(r["cut.c3d"]["message"].as_str().unwrap().contains("--strict: partial"), "{}", r["cut.c3d"]);
    assert!(!strict.join("cut.glb").exists());
    for (name, rep) in &r {
        let clean = plain[name]["status"] == "ok" && plain[name]["warnings"].as_array().unwrap().is_empty();
        assert_eq!(rep["status"], if clean { "ok" } else { "failed" }, "{name}: {rep}");
    }
}

#[test]
fn convert_refuses_a_lost_parameter_section_in_one_line() {
    let d = tmp("flip");
    let mut b = std::fs::read(sample("c3dorg-s03_gait-pig.c3d")).unwrap();
    b[0] ^= 0xff;
    let f = d.join("flipped.c3d");
    std::fs::write(&f, &b).unwrap();
    let o = bin().arg("convert").arg(&f).arg("-o").arg(d.join("x.glb")).output().unwrap();
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains("flipped.c3d: byte 0: the parameter section cannot be found"), "{err}");
}

/// Runs `tasks` simulated array tasks (each a set of environment variables) over one library and checks
/// that their shards cover every file exactly once.
fn covers_once(lib: &Path, out: &Path, files: usize, tasks: &[Vec<(&str, String)>], extra: &[&str]) {
    let mut seen: BTreeMap<String, usize> = BTreeMap::new();
    for env in tasks {
        let mut cmd = bin();
        cmd.arg("batch").arg(lib).arg("-o").arg(out).args(["--to", "bvh", "--json", "--shard", "auto"]);
        cmd.args(extra).envs(env.iter().map(|(k, v)| (k, v)));
        let o = cmd.output().unwrap();
        assert_eq!(o.status.code(), Some(0), "{env:?}: {}", stderr(&o));
        for name in reports(&o).keys() {
            *seen.entry(name.clone()).or_default() += 1;
        }
    }
    assert_eq!(seen.len(), files, "{seen:?}");
    assert!(seen.values().all(|&c| c == 1), "{seen:?}");
}

#[test]
fn the_shards_of_simulated_array_tasks_cover_every_file_once() {
    let d = tmp("shards");
    let lib = d.join("lib");
    std::fs::create_dir_all(lib.join("sub")).unwrap();
    let files = 11;
    for k in 0..files {
        let dir = if k % 3 == 0 { lib.join("sub") } else { lib.clone() };
        std::fs::write(dir.join(format!("t{k:02}.bvh")), small_bvh(4)).unwrap();
    }
    // Slurm --array=1-9:4 (ids 1, 5, 9)
    let slurm: Vec<_> = [1, 5, 9]
        .iter()
        .map(|id| {
            vec![
                ("SLURM_ARRAY_TASK_ID", id.to_string()),
                ("SLURM_ARRAY_TASK_MIN", "1".into()),
                ("SLURM_ARRAY_TASK_MAX", "9".into()),
                ("SLURM_ARRAY_TASK_COUNT", "3".into()),
            ]
        })
        .collect();
    covers_once(&lib, &d.join("slurm"), files, &slurm, &[]);
    // Kubernetes Indexed Job, completions 4
    let k8s: Vec<_> = (0..4).map(|i| vec![("JOB_COMPLETION_INDEX", i.to_string())]).collect();
    covers_once(&lib, &d.join("k8s"), files, &k8s, &["--shard-count", "4"]);
    // AWS Batch array of size 5
    let aws: Vec<_> = (0..5).map(|i| vec![("AWS_BATCH_JOB_ARRAY_INDEX", i.to_string())]).collect();
    covers_once(&lib, &d.join("aws"), files, &aws, &["--shard-count", "5"]);
    // SGE -t 2-12:5 (ids 2, 7, 12)
    let sge: Vec<_> = [2, 7, 12]
        .iter()
        .map(|id| {
            vec![
                ("SGE_TASK_ID", id.to_string()),
                ("SGE_TASK_FIRST", "2".into()),
                ("SGE_TASK_LAST", "12".into()),
                ("SGE_TASK_STEPSIZE", "5".into()),
            ]
        })
        .collect();
    covers_once(&lib, &d.join("sge"), files, &sge, &[]);
    // more tasks than files: the extra tasks convert nothing and succeed
    let many: Vec<_> = (0..13).map(|i| vec![("JOB_COMPLETION_INDEX", i.to_string())]).collect();
    covers_once(&lib, &d.join("many"), files, &many, &["--shard-count", "13"]);
}
