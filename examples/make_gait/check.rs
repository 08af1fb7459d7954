//! `--check`: the written set against its manifest (see the program's docs).

use super::walk;
use sdmp::arm::Arm;
use std::path::Path;

/// Reads a written walk: its times and postures.
fn read(path: &Path) -> Result<(Vec<f64>, Vec<[f64; 3]>), String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut lines = text.lines();
    if lines.next() != Some("t,hip,knee,ankle") {
        return Err(format!(
            "{}: header is not t,hip,knee,ankle",
            path.display()
        ));
    }
    let (mut t, mut q) = (Vec::new(), Vec::new());
    for l in lines {
        let v: Vec<f64> = l
            .split(',')
            .map(|x| x.parse::<f64>().map_err(|e| e.to_string()))
            .collect::<Result<_, _>>()?;
        t.push(v[0]);
        q.push([v[1], v[2], v[3]]);
    }
    Ok((t, q))
}

/// The period from the hip's upward crossings of its mean (with a 0.05 rad hysteresis),
/// interpolated between samples; the median interval.
pub fn hip_period(t: &[f64], q: &[[f64; 3]]) -> Option<f64> {
    let mean = q.iter().map(|r| r[0]).sum::<f64>() / q.len() as f64;
    let mut armed = false;
    let mut ups = Vec::new();
    for k in 1..q.len() {
        let (a, b) = (q[k - 1][0] - mean, q[k][0] - mean);
        if b < -0.05 {
            armed = true;
        }
        if armed && a < 0.0 && b >= 0.0 {
            ups.push(t[k - 1] + (t[k] - t[k - 1]) * a / (a - b));
            armed = false;
        }
    }
    let mut d: Vec<f64> = ups.windows(2).map(|w| w[1] - w[0]).collect();
    if d.is_empty() {
        return None;
    }
    d.sort_by(f64::total_cmp);
    Some(d[d.len() / 2])
}

/// The highest joint speed (central differences) as a fraction of the leg's velocity
/// limit, and the smallest position-limit margin, over a walk.
fn execution(leg: &Arm, t: &[f64], q: &[[f64; 3]]) -> (f64, f64) {
    let mut speed = 0.0f64;
    for k in 1..q.len() - 1 {
        for (d, lim) in leg.velocity_limits().iter().enumerate() {
            let v = (q[k + 1][d] - q[k - 1][d]) / (t[k + 1] - t[k - 1]);
            speed = speed.max(v.abs() / lim.unwrap_or(f64::INFINITY));
        }
    }
    let margin = q
        .iter()
        .map(|r| leg.limit_margin(r))
        .fold(f64::INFINITY, f64::min);
    (speed, margin)
}

fn num(v: &serde_json::Value, key: &str) -> f64 {
    v[key].as_f64().unwrap_or(f64::NAN)
}

/// Checks every walk of `dir` against `dir/manifest.json`; prints one line per walk.
pub fn check(leg: &Arm, dir: &Path) -> Result<(), String> {
    let text = std::fs::read_to_string(dir.join("manifest.json")).map_err(|e| e.to_string())?;
    let man: serde_json::Value = serde_json::from_str(&text).map_err(|e| e.to_string())?;
    let band = [
        man["band"][0].as_f64().ok_or("manifest: band")?,
        man["band"][1].as_f64().ok_or("manifest: band")?,
    ];
    let mut bad = Vec::new();
    for d in man["demos"].as_array().ok_or("manifest: no demos")? {
        let file = d["file"].as_str().ok_or("manifest: a demo without file")?;
        let (t, q) = read(&dir.join(file))?;
        let (period, rate, cycles) = (num(d, "period"), num(d, "rate_hz"), num(d, "cycles"));
        let expect = (cycles * period * rate).floor() as usize + 1;
        let dropped = d["irregular"] == "dropped";
        let count_ok = t.len() + usize::from(dropped) == expect;
        let p = hip_period(&t, &q).unwrap_or(f64::NAN);
        let fk_err = q
            .iter()
            .map(|r| {
                let mine = walk::points(r)[2];
                let lib = leg.fk(r).tip;
                (lib[0] - mine[0])
                    .abs()
                    .max(lib[1].abs())
                    .max((lib[2] - mine[1]).abs())
            })
            .fold(0.0, f64::max);
        let (speed, margin) = execution(leg, &t, &q);
        let from = if d["standing_start"] == true {
            period
        } else {
            f64::NEG_INFINITY
        };
        let m = walk::measure_rows(&t, &q, from, band);
        let (dh, db) = (
            m.step_height - num(d, "step_height"),
            m.band_low - num(d, "band_low"),
        );
        println!(
            "  {file}: {} samples at {rate} Hz, period {p:.4} s (manifest {period}), fk {fk_err:.1e} m, \
             step height {:.4} m ({dh:+.4}), band low {:.4} m ({db:+.4}), \
             peak speed {:.0} % of the limit, limit margin {margin:.2} rad",
            t.len(),
            m.step_height,
            m.band_low,
            100.0 * speed
        );
        if !count_ok
            || (p / period - 1.0).abs() > 0.01
            || fk_err > 1e-9
            || dh.abs() > 2e-3
            || db.abs() > 2e-3
        {
            bad.push(file.to_string());
        }
    }
    if bad.is_empty() {
        println!("check: every walk matches the manifest");
        Ok(())
    } else {
        Err(format!("check failed for {}", bad.join(", ")))
    }
}
