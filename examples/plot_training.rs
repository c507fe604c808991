//! Draws a training curve from a `metrics.csv` written by `train_g1`: episode length, each agent's mean episode
//! return, force level, penalty scale, α and transitions per second, against wall-clock minutes.
//!
//! `cargo run --release --example plot_training -- --metrics runs/train_g1/metrics.csv --out curve.png
//! [--font /usr/share/fonts/truetype/dejavu/DejaVuSans.ttf]`
//!
//! Text needs a TrueType font; the default is DejaVu Sans where Debian installs it (`fonts-dejavu-core`).

use std::collections::HashMap;
use std::path::PathBuf;

use plotters::prelude::*;

/// A panel: its title and its named series.
type Panel<'a> = (&'a str, Vec<(&'a str, Vec<f64>)>);

struct Args {
    metrics: PathBuf,
    out: PathBuf,
    font: PathBuf,
}

fn parse_args() -> Result<Args, String> {
    let mut a = Args {
        metrics: PathBuf::from("runs/train_g1/metrics.csv"),
        out: PathBuf::from("curve.png"),
        font: PathBuf::from(hafo::plot::DEFAULT_FONT),
    };
    let argv: Vec<String> = std::env::args().skip(1).collect();
    let mut it = argv.iter();
    while let Some(flag) = it.next() {
        let v = it.next().ok_or_else(|| format!("{flag} needs a value"))?;
        match flag.as_str() {
            "--metrics" => a.metrics = PathBuf::from(v),
            "--out" => a.out = PathBuf::from(v),
            "--font" => a.font = PathBuf::from(v),
            other => return Err(format!("unknown flag {other} (use --metrics --out --font)")),
        }
    }
    Ok(a)
}

/// The CSV as columns of numbers (NaN where a cell does not parse).
fn read_columns(path: &PathBuf) -> Result<HashMap<String, Vec<f64>>, String> {
    let text =
        std::fs::read_to_string(path).map_err(|e| format!("--metrics {}: {e}", path.display()))?;
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .ok_or_else(|| format!("{}: empty file", path.display()))?
        .split(',')
        .map(str::to_string)
        .collect();
    let mut cols: HashMap<String, Vec<f64>> =
        header.iter().map(|h| (h.clone(), Vec::new())).collect();
    for (row, line) in lines.enumerate() {
        let cells: Vec<&str> = line.split(',').collect();
        if cells.len() != header.len() {
            return Err(format!(
                "{}: line {} has {} cells, the header {}",
                path.display(),
                row + 2,
                cells.len(),
                header.len()
            ));
        }
        for (h, c) in header.iter().zip(cells) {
            cols.get_mut(h)
                .expect("header key")
                .push(c.parse().unwrap_or(f64::NAN));
        }
    }
    Ok(cols)
}

fn main() -> std::process::ExitCode {
    match run() {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("plot_training: {e}");
            std::process::ExitCode::from(2)
        }
    }
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let args = parse_args()?;
    hafo::plot::register_font(&args.font)?;
    let cols = read_columns(&args.metrics)?;
    let get = |k: &str| cols.get(k).cloned().unwrap_or_default();
    // Wall-clock minutes: running sum of collection and learning time.
    let (c, l) = (get("collection_time"), get("learning_time"));
    let mut t = 0.0;
    let minutes: Vec<f64> = c
        .iter()
        .zip(&l)
        .map(|(a, b)| {
            t += a + b;
            t / 60.0
        })
        .collect();
    let panels: [Panel; 6] = [
        (
            "mean episode length (policy steps)",
            vec![("length", get("mean_episode_length"))],
        ),
        (
            "mean episode return",
            vec![
                ("lower body", get("lower_body/mean_episode_return")),
                ("upper body", get("upper_body/mean_episode_return")),
            ],
        ),
        (
            "force curriculum level",
            vec![("force level", get("env/force_level"))],
        ),
        (
            "reward penalty scale",
            vec![("penalty scale", get("env/penalty_scale"))],
        ),
        ("imitation alpha", vec![("alpha", get("env/alpha"))]),
        (
            "transitions per second",
            vec![("steps/s", get("steps_per_second"))],
        ),
    ];
    let root = BitMapBackend::new(&args.out, (1500, 900)).into_drawing_area();
    root.fill(&WHITE)?;
    let areas = root.split_evenly((2, 3));
    let t_max = minutes.last().copied().unwrap_or(1.0).max(1e-3);
    for (area, (title, series)) in areas.iter().zip(panels.iter()) {
        let finite = series
            .iter()
            .flat_map(|(_, v)| v.iter().copied().filter(|x| x.is_finite()));
        let (lo, hi) = finite.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(x), b.max(x))
        });
        let (lo, hi) = if lo.is_finite() { (lo, hi) } else { (0.0, 1.0) };
        let pad = ((hi - lo) * 0.05).max(1e-6);
        let mut chart = ChartBuilder::on(area)
            .caption(*title, ("sans-serif", 20))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..t_max, (lo - pad)..(hi + pad))?;
        chart
            .configure_mesh()
            .x_desc("wall time (min)")
            .label_style(("sans-serif", 14))
            .draw()?;
        let colours = [BLUE, RED];
        for (k, (name, values)) in series.iter().enumerate() {
            let colour = colours[k % colours.len()];
            let points: Vec<(f64, f64)> = minutes
                .iter()
                .zip(values)
                .filter(|(_, v)| v.is_finite())
                .map(|(&x, &y)| (x, y))
                .collect();
            chart
                .draw_series(LineSeries::new(points, colour.stroke_width(2)))?
                .label(*name)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour));
        }
        if series.len() > 1 {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .label_font(("sans-serif", 14))
                .draw()?;
        }
    }
    root.present()?;
    println!("wrote {}", args.out.display());
    Ok(())
}
