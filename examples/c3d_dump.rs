//! Prints our raw reading of a C3D file as JSON, for `scripts/compare_c3d.py`: positions in the file's
//! units and axes (the Take's metres and +Y up converted back), validity, residuals, camera masks, labels,
//! rate, first frame, analog samples and events.
//!
//! Usage: `cargo run --release --example c3d_dump FILE [OUT.json]` (stdout without OUT).

use std::path::PathBuf;

use serde_json::{Value, json};

fn num(x: f64) -> Value {
    if x.is_finite() { json!(x) } else { Value::Null }
}

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args_os().skip(1);
    let path = PathBuf::from(args.next().ok_or_else(|| anyhow::anyhow!("usage: c3d_dump FILE [OUT.json]"))?);
    let out = args.next().map(PathBuf::from);
    let bytes = std::fs::read(&path)?;
    let take = mocapseg::read::c3d::read(&path, &bytes)?;
    let src = &take.source;
    let (mut labels, mut positions, mut valid, mut residuals, mut masks) =
        (vec![], Vec::new(), Vec::new(), Vec::new(), Vec::new());
    if let Some(m) = &take.markers {
        labels = m.labels.clone();
        positions.reserve(m.sample_count() * 3);
        for (p, r) in m.positions().zip(m.residuals()) {
            let v = src.up_axis.from_y_up([p[0] as f64, p[1] as f64, p[2] as f64]);
            for c in v {
                positions.push(num(c / src.metres_per_unit));
            }
            valid.push(r >= 0.0);
            residuals.push(num(r as f64));
        }
        masks = (0..m.sample_count()).map(|i| m.camera_mask(i)).collect();
    }
    let analog = take.analog.as_ref().map(|a| {
        json!({
            "rate": a.rate, "labels": a.labels, "units": a.units,
            "channels": a.labels.len(),
            "data": a.data.iter().map(|&x| num(x as f64)).collect::<Vec<_>>(),
        })
    });
    let doc = json!({
        "file": path.display().to_string(),
        "processor": src.processor, "storage": src.storage, "scale": src.point_scale,
        "unit": src.unit, "unit_origin": src.unit_origin, "metres_per_unit": src.metres_per_unit,
        "up_axis": src.up_axis, "software": src.software,
        "rate": take.frame_rate, "first_frame": take.first_frame, "frames": take.frames,
        "points": labels.len(), "labels": labels,
        "positions": positions, "valid": valid, "residuals": residuals, "camera_masks": masks,
        "analog": analog,
        "events": take.events,
        "groups": take.parameters.iter().map(|g| g.name.clone()).collect::<Vec<_>>(),
        "warnings": take.warnings,
    });
    let text = serde_json::to_string(&doc)?;
    match out {
        Some(o) => std::fs::write(o, text)?,
        None => println!("{text}"),
    }
    Ok(())
}
