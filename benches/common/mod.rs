//! Inputs shared by the criterion benches (each bench that needs them says `mod common;`).

use sdmp::learn::{Demonstration, Demonstrations};

/// 15 synthetic 4-DoF demonstrations x 1000 samples (different amplitudes, phases and
/// durations 1.0-1.7 s): the learning benchmark's input and the W1 model's source.
pub fn synthetic_demos() -> Demonstrations {
    let demos = (0..15)
        .map(|m| {
            let dur = 1.0 + 0.05 * m as f64;
            let t: Vec<f64> = (0..1000).map(|c| dur * c as f64 / 999.0).collect();
            let mut y = Vec::with_capacity(4000);
            for &tt in &t {
                let u = tt / dur;
                for d in 0..4 {
                    let a = 0.3 + 0.05 * ((m * (d + 1)) % 7) as f64;
                    y.push(
                        a * (std::f64::consts::PI * u * (1.0 + d as f64)).sin() * (1.0 - u)
                            + 0.2 * d as f64 * u,
                    );
                }
            }
            Demonstration::new(format!("d{m}"), 4, t, y).unwrap()
        })
        .collect();
    Demonstrations::new((1..=4).map(|d| format!("q{d}")).collect(), demos).unwrap()
}
