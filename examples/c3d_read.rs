//! Reads a C3D file (streaming, as `mocapseg` does) and prints a checksum of what it read, for
//! `scripts/bench_c3d.sh`: `c3d_read FILE`.

fn main() -> anyhow::Result<()> {
    let path = std::path::PathBuf::from(
        std::env::args().nth(1).ok_or_else(|| anyhow::anyhow!("usage: c3d_read FILE"))?,
    );
    let take = mocapseg::read::c3d::open(&path)?;
    let mut sum = 0.0f64;
    let mut valid = 0usize;
    if let Some(m) = &take.markers {
        for i in 0..m.sample_count() {
            if m.residual(i) >= 0.0 {
                let p = m.position(i);
                sum += (p[0] + p[1] + p[2]) as f64;
                valid += 1;
            }
        }
    }
    let analog: f64 = take.analog.as_ref().map(|a| a.data.iter().map(|&x| x as f64).sum()).unwrap_or(0.0);
    println!("frames={} valid={valid} sum={sum:.6} analog_sum={analog:.6}", take.frames);
    Ok(())
}
