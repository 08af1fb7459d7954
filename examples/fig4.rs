//! The paper's synthetic experiment (Section II.D, Fig. 4), end to end.
//!
//! Ten demos `y_m(t) = (1 + 0.25 m) sin(2 pi t - pi/2) + (1 + 0.25 m)`, m = 1..10, on
//! [0, 2] s (1001 samples); `alpha_z = beta_z = 1.5`, `alpha_x = 0.2`, `tau = 0.13 s`
//! (x(2 s) = 0.046 < 0.05); default regressor (GPR) and default energy rule for J.
//!
//! `cargo run --release --example fig4 [OUT_DIR]` (default `target/fig4`) writes
//! `demos.csv`, `goals.csv`, `taus.csv`, `styles.csv` (t, then one column per curve),
//! `spectrum.csv`, and the four-panel figure `fig4.svg` (SVG: plotters' bitmap text needs a
//! font feature this crate does not enable):
//! (a) the demonstrations, (b) rollouts to several goals, (c) several tau, (d) several styles.

use std::path::PathBuf;

use plotters::coord::Shift;
use plotters::prelude::*;
use sdmp::dmp::DmpConstants;
use sdmp::learn::{learn, Demonstration, Demonstrations, LearnConfig, LearnOptions, TauRule};
use sdmp::model::Model;
use sdmp::rollout::{rollout, RolloutSpec, StyleSchedule};

type Curves = Vec<(String, Vec<(f64, f64)>)>;

fn demos() -> Demonstrations {
    let n = 1001;
    let demos = (1..=10)
        .map(|m| {
            let t: Vec<f64> = (0..n).map(|c| 2.0 * c as f64 / (n - 1) as f64).collect();
            let a = 1.0 + 0.25 * m as f64;
            let y = t
                .iter()
                .map(|t| {
                    a * (2.0 * std::f64::consts::PI * t - std::f64::consts::FRAC_PI_2).sin() + a
                })
                .collect();
            Demonstration::new(format!("demo_{m:02}"), 1, t, y).expect("valid demo")
        })
        .collect();
    Demonstrations::new(vec!["y".into()], demos).expect("valid demos")
}

fn run(model: &Model, s: f64, goal: f64, tau: f64, duration: f64) -> Vec<(f64, f64)> {
    let spec = RolloutSpec {
        style: StyleSchedule::Constant(vec![s]),
        y0: vec![0.0],
        v0: Vec::new(),
        goal: vec![goal],
        tau,
        dt: model.dt,
        duration,
    };
    let t = rollout(model, &spec).expect("rollout");
    t.t.iter()
        .zip(&t.positions)
        .map(|(a, b)| (*a, *b))
        .collect()
}

fn write_csv(path: &std::path::Path, curves: &Curves) -> std::io::Result<()> {
    let mut text = String::from("t");
    for (name, _) in curves {
        text.push(',');
        text.push_str(name);
    }
    text.push('\n');
    let n = curves.iter().map(|c| c.1.len()).max().unwrap_or(0);
    for k in 0..n {
        let t = curves
            .iter()
            .find_map(|c| c.1.get(k).map(|p| p.0))
            .unwrap_or(0.0);
        text.push_str(&t.to_string());
        for (_, c) in curves {
            text.push(',');
            if let Some(p) = c.get(k) {
                text.push_str(&p.1.to_string());
            }
        }
        text.push('\n');
    }
    std::fs::write(path, text)
}

fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    curves: &Curves,
    text: bool,
) -> Result<(), Box<dyn std::error::Error>>
where
    DB::ErrorType: 'static,
{
    let (mut lo, mut hi, mut tmax) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64);
    for (_, c) in curves {
        for (t, y) in c {
            lo = lo.min(*y);
            hi = hi.max(*y);
            tmax = tmax.max(*t);
        }
    }
    let pad = 0.05 * (hi - lo).max(1e-9);
    let mut builder = ChartBuilder::on(area);
    builder.margin(8);
    if text {
        builder
            .caption(title, ("sans-serif", 18))
            .x_label_area_size(30)
            .y_label_area_size(40);
    }
    let mut chart = builder.build_cartesian_2d(0.0..tmax, (lo - pad)..(hi + pad))?;
    if text {
        chart.configure_mesh().x_desc("t [s]").y_desc("y").draw()?;
    } else {
        // no font rasteriser in this build: a frame and the zero line instead of labels
        chart.draw_series(std::iter::once(Rectangle::new(
            [(0.0, lo - pad), (tmax, hi + pad)],
            BLACK.stroke_width(1),
        )))?;
        chart.draw_series(LineSeries::new(
            [(0.0, 0.0), (tmax, 0.0)],
            RGBColor(180, 180, 180),
        ))?;
    }
    let n = curves.len().max(1);
    for (i, (name, c)) in curves.iter().enumerate() {
        let color = HSLColor(0.8 * i as f64 / n as f64, 0.75, 0.45);
        chart
            .draw_series(LineSeries::new(c.iter().copied(), color.stroke_width(2)))?
            .label(name.clone())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 15, y)], color.stroke_width(2))
            });
    }
    if !text {
        return Ok(());
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 11))
        .draw()?;
    Ok(())
}

fn figure<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    panels: &[(&str, &Curves)],
    text: bool,
) -> Result<(), Box<dyn std::error::Error>>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let areas = root.split_evenly((2, 2));
    for (area, (title, curves)) in areas.iter().zip(panels) {
        panel(area, title, curves, text)?;
    }
    root.present()?;
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "target/fig4".into()),
    );
    std::fs::create_dir_all(&out)?;
    let demos = demos();
    let cfg = LearnConfig {
        constants: DmpConstants {
            alpha_z: 1.5,
            beta_z: 1.5,
            alpha_x: 0.2,
            tau: 0.13,
            form: sdmp::dmp::DmpForm::Paper,
            start: sdmp::dmp::StartTerm::Linear,
        },
        options: LearnOptions {
            // the paper's experiment, in the paper's form (eq 7)
            form: sdmp::learn::FormRule::Fixed(sdmp::dmp::DmpForm::Paper),
            tau_rule: TauRule::Fixed,
            ..Default::default()
        },
        ..Default::default()
    };
    let (model, report) = learn(&demos, &cfg)?;
    println!(
        "singular values: {:?}",
        report
            .singular_values
            .iter()
            .map(|s| format!("{s:.3e}"))
            .collect::<Vec<_>>()
    );
    println!(
        "sigma2/sigma1 = {:.3e}; chosen J = {}",
        report.singular_values[1] / report.singular_values[0],
        report.styles
    );
    for d in &report.demos {
        println!(
            "  {}: style {:+.6}, reconstruction rmse {:.3e}",
            d.name, d.style[0], d.rmse
        );
    }
    let tau = model.constants.tau;
    let s5 = model.styles[4][0];

    let a: Curves = demos
        .demos()
        .iter()
        .map(|d| {
            (
                d.name().to_string(),
                d.times()
                    .iter()
                    .zip(d.positions())
                    .map(|(t, y)| (*t, *y))
                    .collect(),
            )
        })
        .collect();
    let b: Curves = [-2.0, 0.0, 2.0, 4.0]
        .iter()
        .map(|g| (format!("g={g}"), run(&model, s5, *g, tau, 3.0)))
        .collect();
    let c: Curves = [0.5, 1.0, 1.5, 2.0]
        .iter()
        .map(|f| {
            (
                format!("tau={:.3}", tau * f),
                run(&model, s5, 0.0, tau * f, 4.0),
            )
        })
        .collect();
    let s1 = model.styles[0][0];
    let s10 = model.styles[9][0];
    let d: Curves = [0.5 * s1, s1, 0.5 * (s1 + s10), s10, 1.5 * s10]
        .iter()
        .map(|s| (format!("s={s:.3}"), run(&model, *s, 0.0, tau, 3.0)))
        .collect();

    write_csv(&out.join("demos.csv"), &a)?;
    write_csv(&out.join("goals.csv"), &b)?;
    write_csv(&out.join("taus.csv"), &c)?;
    write_csv(&out.join("styles.csv"), &d)?;
    let spectrum: String = std::iter::once("j,sigma\n".to_string())
        .chain(
            report
                .singular_values
                .iter()
                .enumerate()
                .map(|(j, s)| format!("{},{s}\n", j + 1)),
        )
        .collect();
    std::fs::write(out.join("spectrum.csv"), spectrum)?;

    let panels = [
        ("(a) demonstrations", &a),
        ("(b) goals (style of demo 5)", &b),
        ("(c) temporal scaling tau", &c),
        ("(d) style parameter s", &d),
    ];
    figure(
        SVGBackend::new(&out.join("fig4.svg"), (1200, 900)).into_drawing_area(),
        &panels,
        true,
    )?;
    figure(
        BitMapBackend::new(&out.join("fig4.png"), (1200, 900)).into_drawing_area(),
        &panels,
        false,
    )?;
    println!(
        "wrote {}/{{demos,goals,taus,styles,spectrum}}.csv, fig4.svg, fig4.png",
        out.display()
    );
    Ok(())
}
