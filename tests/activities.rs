//! Whole-body activities as the CLI writes them (`segment --episodes --json`, defaults), held to the
//! annotation schema (`schemas/annotation.schema.json`, by a small validator of the JSON Schema keywords
//! that schema uses) and to their documented invariants: contiguous half-open stretches covering the
//! take, ids numbered by first appearance, times = frames / rate, labels of at most 64 characters, episode
//! ids that exist. Real takes: the BVH samples shipped in `samples/`, and the two annotated CMU exercise
//! takes of `../shared/data` when that directory is present.

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The errors of `v` against `schema` (resolving `#/$defs/...` in `top`), with JSON-pointer-like paths.
fn validate(v: &Value, schema: &Value, top: &Value, path: &str, errs: &mut Vec<String>) {
    let Some(s) = schema.as_object() else { return };
    if let Some(r) = s.get("$ref").and_then(Value::as_str) {
        let name = r.strip_prefix("#/$defs/").expect("only local $defs references");
        validate(v, &top["$defs"][name], top, path, errs);
    }
    if let Some(any) = s.get("anyOf").and_then(Value::as_array) {
        let ok = any.iter().any(|a| {
            let mut e = Vec::new();
            validate(v, a, top, path, &mut e);
            e.is_empty()
        });
        if !ok {
            errs.push(format!("{path}: matches none of anyOf"));
        }
    }
    if let Some(t) = s.get("type") {
        let types: Vec<&str> = match t {
            Value::String(x) => vec![x.as_str()],
            Value::Array(xs) => xs.iter().filter_map(Value::as_str).collect(),
            _ => vec![],
        };
        let fits = |t: &str| match t {
            "object" => v.is_object(),
            "array" => v.is_array(),
            "string" => v.is_string(),
            "number" => v.is_number(),
            "integer" => v.is_u64() || v.is_i64(),
            "boolean" => v.is_boolean(),
            "null" => v.is_null(),
            _ => false,
        };
        if !types.iter().any(|t| fits(t)) {
            errs.push(format!("{path}: {v} is not of type {types:?}"));
            return;
        }
    }
    if let (Some(min), Some(x)) = (s.get("minimum").and_then(Value::as_f64), v.as_f64())
        && x < min
    {
        errs.push(format!("{path}: {x} < minimum {min}"));
    }
    if let (Some(max), Some(x)) = (s.get("maxLength").and_then(Value::as_u64), v.as_str())
        && x.chars().count() as u64 > max
    {
        errs.push(format!("{path}: {} characters > maxLength {max}", x.chars().count()));
    }
    if let Some(a) = v.as_array() {
        if let Some(n) = s.get("minItems").and_then(Value::as_u64)
            && (a.len() as u64) < n
        {
            errs.push(format!("{path}: fewer than {n} items"));
        }
        if let Some(n) = s.get("maxItems").and_then(Value::as_u64)
            && a.len() as u64 > n
        {
            errs.push(format!("{path}: more than {n} items"));
        }
        if let Some(items) = s.get("items") {
            for (i, x) in a.iter().enumerate() {
                validate(x, items, top, &format!("{path}/{i}"), errs);
            }
        }
    }
    if let Some(o) = v.as_object() {
        for r in s.get("required").and_then(Value::as_array).into_iter().flatten() {
            let r = r.as_str().unwrap();
            if !o.contains_key(r) {
                errs.push(format!("{path}: missing required {r}"));
            }
        }
        let props = s.get("properties").and_then(Value::as_object);
        for (k, x) in o {
            let sub = format!("{path}/{k}");
            if let Some(p) = props.and_then(|p| p.get(k)) {
                validate(x, p, top, &sub, errs);
            } else if let Some(pp) = s.get("patternProperties").and_then(Value::as_object) {
                // the only pattern the schema uses is ^\d+$ (map keys that are symbols)
                for (pat, p) in pp {
                    assert_eq!(pat, "^\\d+$", "validator knows only the digit-key pattern");
                    if !k.is_empty() && k.bytes().all(|b| b.is_ascii_digit()) {
                        validate(x, p, top, &sub, errs);
                    } else if s.get("additionalProperties") == Some(&Value::Bool(false)) {
                        errs.push(format!("{sub}: key does not match {pat}"));
                    }
                }
            } else if let Some(ap) = s.get("additionalProperties") {
                if ap == &Value::Bool(false) {
                    errs.push(format!("{sub}: not allowed"));
                } else {
                    validate(x, ap, top, &sub, errs);
                }
            }
        }
    }
}

fn schema() -> Value {
    let text = std::fs::read_to_string(root().join("schemas/annotation.schema.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

fn segment_json(path: &Path) -> Value {
    let out = Command::new(env!("CARGO_BIN_EXE_mocapseg"))
        .arg("segment")
        .arg(path)
        .args(["--episodes", "--json"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}: {}", path.display(), String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

/// Checks one document; returns its activities.
fn check(path: &Path) -> Vec<Value> {
    let doc = segment_json(path);
    let schema = schema();
    let mut errs = Vec::new();
    validate(&doc, &schema, &schema, "", &mut errs);
    assert!(errs.is_empty(), "{}: {errs:?}", path.display());
    let frames = doc["frames"].as_u64().unwrap();
    let rate = doc["frame_rate"].as_f64().unwrap();
    let wb = &doc["whole_body"];
    let acts = wb["activities"].as_array().cloned().unwrap_or_default();
    assert!(!acts.is_empty(), "{}: the defaults must give activities", path.display());
    let episode_ids: Vec<u64> =
        wb["episodes"].as_array().unwrap().iter().map(|e| e["id"].as_u64().unwrap()).collect();
    let mut next = 0;
    let mut at = 0;
    for a in &acts {
        let (s, e, id) =
            (a["start"].as_u64().unwrap(), a["end"].as_u64().unwrap(), a["id"].as_u64().unwrap());
        assert_eq!(s, at, "{}: activities must be contiguous", path.display());
        assert!(e > s);
        assert!(id <= next, "{}: ids are numbered by first appearance", path.display());
        next = next.max(id + 1);
        assert!((a["start_time"].as_f64().unwrap() - s as f64 / rate).abs() < 1e-9);
        assert!((a["end_time"].as_f64().unwrap() - e as f64 / rate).abs() < 1e-9);
        let label = a["label"].as_str().unwrap();
        assert!(!label.is_empty() && label.chars().count() <= 64, "{label}");
        for ep in a["episodes"].as_array().unwrap() {
            assert!(episode_ids.contains(&ep.as_u64().unwrap()));
        }
        at = e;
    }
    assert_eq!(at, frames, "{}: activities must cover the take", path.display());
    acts
}

#[test]
fn schema_states_the_label_limit() {
    let s = schema();
    assert_eq!(s["$defs"]["ActivityAnnotation"]["properties"]["label"]["maxLength"], 64);
    // the validator itself rejects what it must
    let mut errs = Vec::new();
    let bad = serde_json::json!({"id": 0, "start": 0, "end": 1, "start_time": 0.0, "end_time": 0.1,
                                 "label": "x".repeat(65)});
    validate(&bad, &s["$defs"]["ActivityAnnotation"], &s, "", &mut errs);
    assert_eq!(errs.len(), 1, "{errs:?}");
    errs.clear();
    validate(&serde_json::json!({"id": -1}), &s["$defs"]["ActivityAnnotation"], &s, "", &mut errs);
    assert!(errs.len() >= 5, "{errs:?}");
}

#[test]
fn sample_takes_give_activities_that_fit_the_schema() {
    check(&root().join("samples").join("xia_angry_13_000.bvh"));
}

#[test]
fn annotated_exercise_takes_give_several_activities() {
    let dir: PathBuf = root().join("../shared/data/bvh");
    if !dir.exists() {
        eprintln!("../shared/data absent: skipped");
        return;
    }
    for name in ["cmu_14_14_exercise.bvh", "cmu_14_20_exercise.bvh"] {
        let acts = check(&dir.join(name));
        // six exercises in 39 s: more than one activity, fewer than one per two seconds
        assert!(acts.len() >= 3 && acts.len() <= 20, "{name}: {} activities", acts.len());
    }
}
