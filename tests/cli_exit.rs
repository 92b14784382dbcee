//! The command line's exit codes, the whole table: the real binary run on the shipped samples. 0 success,
//! 1 a bad input file, 2 usage (an option value outside its range, or options that make no sense
//! together), each usage error one line on stderr naming the option and what it allows.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

#[path = "support/cli.rs"]
mod cli_support;
use cli_support::tmp;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_mocapseg"))
}

fn sample(name: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("samples").join(name).display().to_string()
}

fn run(args: &[&str]) -> Output {
    bin().args(args).output().expect("the binary runs")
}

/// Fails with `what` unless `o` is a usage error: exit 2 and one line on stderr, `mocapseg: ...`. Returns
/// the line.
fn usage_error(o: &Output, what: &str) -> String {
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(2), "{what}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{what}: not one line: {err}");
    assert!(err.starts_with("mocapseg: "), "{what}: {err}");
    err
}

/// (arguments after the subcommand's input and output, words the one line must contain)
const USAGE: &[(&str, &[&str], &[&str])] = &[
    // invalid values: exit 2 naming the option and what is allowed
    ("convert", &["--segments", "0"], &["--segments", "at least 1"]),
    ("convert", &["--segments", "-3"], &["--segments", "at least 1"]),
    ("convert", &["--fps", "0"], &["--fps", "positive"]),
    ("convert", &["--fps", "-25"], &["--fps", "positive"]),
    ("convert", &["--scale", "0"], &["--scale", "positive"]),
    ("convert", &["--max-error", "nan"], &["--max-error", "finite"]),
    ("convert", &["--max-error", "-1"], &["--max-error", "at least 0"]),
    ("convert", &["--max-error=-1"], &["--max-error", "at least 0"]),
    ("convert", &["--max-error-linf", "inf"], &["--max-error-linf", "finite"]),
    ("convert", &["--penalty", "-0.5"], &["--penalty", "at least 0"]),
    ("convert", &["--codebook", "0"], &["--codebook", "at least 1"]),
    ("convert", &["--min-len", "0"], &["--min-len", "at least 1"]),
    ("convert", &["--max-len", "0"], &["--max-len", "at least 1"]),
    ("convert", &["--episodes", "--window", "0"], &["--window", "2 to 32"]),
    ("convert", &["--episodes", "--window", "1"], &["--window", "2 to 32"]),
    ("convert", &["--episodes", "--window", "100"], &["--window", "2 to 32"]),
    ("convert", &["--episodes", "--quant-step", "0.1,-1"], &["--quant-step", "positive"]),
    ("convert", &["--model", "spline"], &["--model spline", "newton, linear"]),
    ("convert", &["--model", "poly", "--degree", "4"], &["--degree 4", "1, 2 or 3"]),
    ("convert", &["--bvh-unit", "furlong"], &["--bvh-unit furlong", "cmu"]),
    ("convert", &["--up", "x"], &["--up", "y, z"]),
    ("convert", &["--episodes", "--whole-body", "all"], &["--whole-body all", "consensus or tuples"]),
    ("convert", &["--bodies", "plug-in-gate"], &["--bodies plug-in-gate", "presets: plug-in-gait"]),
    ("convert", &["--no-such-flag"], &["--no-such-flag"]),
    ("convert", &["--key-error", "0"], &["--key-error", "positive"]),
    ("convert", &["--key-error", "nan"], &["--key-error", "positive"]),
    ("convert", &["--key-error", "-0.001"], &["--key-error", "positive"]),
    // combinations that make no sense
    ("convert", &["--segments", "5", "--max-error", "0.1"], &["--segments and --max-error", "one of"]),
    ("convert", &["--penalty", "1", "--max-error-linf", "0.1"], &["--max-error-linf and --penalty"]),
    ("convert", &["--episodes", "--quant-step", "0.1", "--codebook", "4"], &["--quant-step and --codebook"]),
    ("convert", &["--window", "5"], &["--window applies to --episodes"]),
    ("convert", &["--threshold", "3"], &["--threshold applies to --episodes"]),
    ("convert", &["--whole-body", "tuples"], &["--whole-body applies to --episodes"]),
    ("convert", &["--degree", "2"], &["--degree applies to --model poly"]),
    ("convert", &["--bodies", "plug-in-gait"], &["--bodies plug-in-gait applies to C3D", "BVH"]),
    ("convert", &["--ignore-residual"], &["--ignore-residual applies to C3D"]),
    ("convert", &["--model", "l2"], &["--model l2 is for CSV/NPY signals"]),
    ("convert", &["--rate", "100"], &["--rate applies to CSV/NPY signals"]),
    ("convert", &["--fill-gaps"], &["--fill-gaps applies to marker files", "BVH"]),
    ("convert", &["--fill-gaps", "--max-gap", "0"], &["--max-gap", "positive"]),
    ("convert", &["--max-gap", "0.3"], &["--max-gap applies to --fill-gaps"]),
    ("segment", &["--fill-gaps"], &["--fill-gaps applies to marker files", "BVH"]),
    ("signal", &["--model", "l2", "--fill-gaps"], &["--fill-gaps applies to marker files", "signal"]),
    ("signal", &["--model", "l2", "--gait-events"], &["--gait-events applies to captures", "signal"]),
    ("segment", &["--segments", "0"], &["--segments", "at least 1"]),
    ("segment", &["--max-error", "-1"], &["--max-error", "at least 0"]),
    ("segment", &["--segments", "2", "--penalty", "1"], &["--segments and --penalty"]),
    ("segment", &["--bodies", "plug-in-gait"], &["--bodies plug-in-gait applies to C3D"]),
    ("inspect", &["--fps", "0"], &["--fps", "positive"]),
    ("signal", &["--segments", "2"], &["is a signal", "--model l2 or --model poly"]),
    ("signal", &["--model", "newton", "--segments", "2"], &["--model newton is for captures"]),
    ("signal", &["--model", "l2", "--bodies", "plug-in-gait"], &["--bodies plug-in-gait applies to C3D"]),
    ("signal", &["--model", "l2", "--rate", "0"], &["--rate", "positive"]),
    ("episodes", &["--mode", "fast"], &["--mode fast", "classic, bidirectional"]),
    ("episodes", &["--window", "1"], &["--window", "2 to 32"]),
    ("batch", &["--shard", "0/3"], &["--shard", "1 <= I <= N"]),
    ("batch", &["--shard", "4/3"], &["--shard", "1 <= I <= N"]),
    ("batch", &["--shard", "two"], &["--shard", "auto"]),
    ("batch", &["--jobs", "0"], &["--jobs", "at least 1"]),
    ("batch", &["--to", "fbx"], &["--to", "glb"]),
    ("batch", &["--rate", "100"], &["--rate applies to CSV/NPY signals"]),
    ("batch", &["--shard-count", "4"], &["--shard-count applies to --shard auto"]),
    ("batch", &["--shard", "1/2", "--shard-count", "4"], &["--shard-count applies to --shard auto"]),
    ("batch", &["--segments", "5", "--max-error", "0.1"], &["--segments and --max-error"]),
    ("batch", &["--model", "poly"], &["--model poly is for CSV/NPY signals"]),
    ("batch", &["--to", "bvh", "--key-error", "0.001"], &["--key-error", "--to glb"]),
    ("batch", &["--key-error", "0"], &["--key-error", "positive"]),
];

fn command(sub: &str, out: &std::path::Path, extra: &[&str]) -> Vec<String> {
    let mut v: Vec<String> = match sub {
        "signal" => {
            let csv = out.join("s.csv");
            std::fs::write(&csv, "a\n0\n0\n1\n1\n").unwrap();
            vec!["segment".into(), csv.display().to_string()]
        }
        "episodes" => {
            let text = out.join("t.txt");
            std::fs::write(&text, "the cat sat on the mat\n").unwrap();
            vec!["episodes".into(), "--text".into(), text.display().to_string()]
        }
        _ => vec![sub.into(), sample("xia_angry_13_000.bvh")],
    };
    match sub {
        "convert" => v.extend(["-o".into(), out.join("out.glb").display().to_string()]),
        "batch" => v.extend(["-o".into(), out.join("batch").display().to_string()]),
        _ => {}
    }
    v.extend(extra.iter().map(|s| s.to_string()));
    v
}

#[test]
fn every_usage_error_exits_2_in_one_line_naming_the_option() {
    let d = tmp("usage");
    for (sub, extra, words) in USAGE {
        let args = command(sub, &d, extra);
        let refs: Vec<&str> = args.iter().map(String::as_str).collect();
        let err = usage_error(&run(&refs), &format!("{sub} {extra:?}"));
        for w in *words {
            assert!(err.contains(w), "{sub} {extra:?}: {err:?} lacks {w:?}");
        }
        // a usage error writes nothing
        assert!(!d.join("out.glb").exists(), "{sub} {extra:?} wrote an output");
    }
}

/// The variables a scheduler's array job sets (Slurm, Kubernetes, AWS Batch, Grid Engine).
const SCHEDULERS: [&str; 4] =
    ["SLURM_ARRAY_TASK_ID", "JOB_COMPLETION_INDEX", "AWS_BATCH_JOB_ARRAY_INDEX", "SGE_TASK_ID"];

/// `batch --shard auto` on a sample, with no scheduler's variable set but those of `env`.
fn shard_auto(out: &Path, env: &[(&str, &str)]) -> Output {
    let mut cmd = bin();
    for var in SCHEDULERS {
        cmd.env_remove(var);
    }
    cmd.envs(env.iter().copied())
        .args(["batch", &sample("xia_angry_13_000.bvh"), "-o"])
        .arg(out.join("o"))
        .args(["--shard", "auto"])
        .output()
        .unwrap()
}

#[test]
fn shard_auto_without_a_scheduler_is_a_usage_error_naming_the_variables() {
    let d = tmp("auto");
    let err = usage_error(&shard_auto(&d, &[]), "no scheduler");
    for var in SCHEDULERS {
        assert!(err.contains(var), "{err}");
    }
    // Kubernetes gives no count: the option is named
    let err = usage_error(&shard_auto(&d, &[("JOB_COMPLETION_INDEX", "0")]), "Kubernetes");
    assert!(err.contains("--shard-count"), "{err}");
}

#[test]
fn bad_input_files_exit_1_and_success_exits_0() {
    let d = tmp("input");
    let garbage = d.join("garbage.c3d");
    std::fs::write(&garbage, b"not a c3d file at all").unwrap();
    let missing = d.join("missing.bvh");
    let bad_bodies = d.join("bodies.json");
    std::fs::write(&bad_bodies, b"{ not json").unwrap();
    let out = d.join("o.glb").display().to_string();
    let cases: Vec<(Vec<String>, i32)> = vec![
        (vec!["convert".into(), garbage.display().to_string(), "-o".into(), out.clone()], 1),
        (vec!["convert".into(), missing.display().to_string(), "-o".into(), out.clone()], 1),
        (vec!["inspect".into(), garbage.display().to_string()], 1),
        (vec!["segment".into(), missing.display().to_string()], 1),
        (
            vec![
                "segment".into(),
                sample("c3dorg-s03_gait-pig.c3d"),
                "--bodies".into(),
                bad_bodies.display().to_string(),
            ],
            1,
        ),
        // refused by the writer: one line, without the reader's warnings that came before
        (
            vec![
                "convert".into(),
                sample("c3dorg-s03_gait-pig.c3d"),
                "-o".into(),
                d.join("x.bvh").display().to_string(),
            ],
            1,
        ),
        (vec!["inspect".into(), sample("xia_angry_13_000.bvh")], 0),
        (vec!["convert".into(), sample("xia_angry_13_000.bvh"), "-o".into(), out.clone()], 0),
        (vec!["segment".into(), sample("xia_angry_13_000.bvh"), "--segments".into(), "3".into()], 0),
        (vec!["segment".into(), sample("xia_angry_13_000.bvh"), "--max-error".into(), "0.5".into()], 0),
    ];
    for (args, code) in cases {
        let refs: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = run(&refs);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(code), "{args:?}: {err}");
        if code == 1 {
            assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
            // the one line names the bad file
            let bad = ["garbage.c3d", "missing.bvh", "bodies.json", "x.bvh"];
            let named = bad.iter().find(|b| args.iter().any(|a| a.ends_with(*b))).unwrap();
            assert!(err.contains(named), "{args:?}: {err}");
        }
    }
}

#[test]
fn key_error_is_refused_for_formats_that_key_every_frame() {
    let d = tmp("keys");
    for ext in ["bvh", "c3d", "trc"] {
        let out = d.join(format!("out.{ext}"));
        let o = run(&[
            "convert",
            &sample("xia_angry_13_000.bvh"),
            "-o",
            &out.display().to_string(),
            "--key-error",
            "0.001",
        ]);
        let err = usage_error(&o, ext);
        assert!(
            err.contains("--key-error")
                && err.contains(".glb")
                && err.contains(".usda")
                && err.contains(&format!("out.{ext}")),
            "{err}"
        );
        assert!(!out.exists(), "{ext}: a refused conversion wrote its output");
    }
}

#[test]
fn help_and_version_exit_0() {
    for args in [&["--help"][..], &["--version"], &["batch", "--help"]] {
        let o = run(args);
        assert_eq!(o.status.code(), Some(0), "{args:?}");
        assert!(!o.stdout.is_empty());
    }
}
