//! SVG plots (plotters, SVG backend: no system fonts needed): learning curves from a run's
//! metrics and agent trajectories from an episode. Files are written atomically.

use std::path::{Path, PathBuf};

use plotters::prelude::*;

use super::EpisodeResult;

const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

type Series = (String, Vec<(f64, f64)>);

/// Plot `loss.svg` (training loss and Q mean) and `success.svg` (periodic evaluation) into
/// `dir` from metrics JSONL records; returns the files written.
pub fn plot_learning_curves(
    records: &[serde_json::Value],
    dir: &Path,
) -> anyhow::Result<Vec<PathBuf>> {
    let pick = |kind: &str, key: &str| -> Vec<(f64, f64)> {
        records
            .iter()
            .filter(|r| r["kind"] == kind)
            .filter_map(|r| Some((r["step"].as_f64()?, r[key].as_f64()?)))
            .filter(|(_, y)| y.is_finite())
            .collect()
    };
    let mut written = Vec::new();
    let train = vec![
        ("loss".to_string(), pick("train", "loss")),
        ("q_mean".to_string(), pick("train", "q_mean")),
    ];
    let path = dir.join("loss.svg");
    line_chart(&path, "training", "update", &train)?;
    written.push(path);
    let eval = vec![
        ("train tasks".to_string(), pick("eval", "train_success")),
        ("test tasks".to_string(), pick("eval", "test_success")),
    ];
    let path = dir.join("success.svg");
    line_chart(&path, "success rate (periodic evaluation)", "update", &eval)?;
    written.push(path);
    Ok(written)
}

fn line_chart(path: &Path, title: &str, x_desc: &str, series: &[Series]) -> anyhow::Result<()> {
    let points = series.iter().flat_map(|(_, p)| p.iter());
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for (x, y) in points {
        (x0, x1, y0, y1) = (x0.min(*x), x1.max(*x), y0.min(*y), y1.max(*y));
    }
    if x0 > x1 {
        (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
    }
    let pad = ((y1 - y0) * 0.05).max(1e-6);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (900, 500)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_err)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(x0..x1.max(x0 + 1.0), (y0 - pad)..(y1 + pad))
            .map_err(plot_err)?;
        chart.configure_mesh().x_desc(x_desc).draw().map_err(plot_err)?;
        for (i, (name, pts)) in series.iter().enumerate() {
            let color = PALETTE[i % PALETTE.len()];
            chart
                .draw_series(LineSeries::new(pts.iter().copied(), color.stroke_width(2)))
                .map_err(plot_err)?
                .label(name.as_str())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
        }
        finish(&mut chart, &root)?;
    }
    murmur_language::files::replace_named(path, svg.as_bytes())
}

/// Plot one episode's trajectories in the arena (goals as circles of the success radius).
pub fn plot_trajectories(
    episode: &EpisodeResult,
    labels: &[String],
    arena_size: f64,
    success_distance: f64,
    path: &Path,
) -> anyhow::Result<()> {
    let h = arena_size / 2.0;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (700, 760)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_err)?;
        let caption = format!("trajectories (final mean distance {:.2} m)", episode.final_distance);
        // x = east, y = north, so the plot reads like a map.
        let mut chart = ChartBuilder::on(&root)
            .caption(caption, ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(35)
            .y_label_area_size(45)
            .build_cartesian_2d(-h..h, -h..h)
            .map_err(plot_err)?;
        chart.configure_mesh().x_desc("east (m)").y_desc("north (m)").draw().map_err(plot_err)?;
        for (i, traj) in episode.trajectories.iter().enumerate() {
            let color = PALETTE[i % PALETTE.len()];
            let pts: Vec<(f64, f64)> = traj.iter().map(|p| (p[1], p[0])).collect();
            let label = labels.get(i).cloned().unwrap_or_else(|| format!("agent {i}"));
            chart
                .draw_series(LineSeries::new(pts.clone(), color.stroke_width(2)))
                .map_err(plot_err)?
                .label(label)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
            if let Some(start) = pts.first() {
                chart
                    .draw_series(std::iter::once(Circle::new(*start, 4, color.filled())))
                    .map_err(plot_err)?;
            }
            let g = episode.goals[i];
            let r = success_distance;
            let ring: Vec<(f64, f64)> = (0..=48)
                .map(|k| {
                    let t = k as f64 / 48.0 * std::f64::consts::TAU;
                    (g[1] + r * t.cos(), g[0] + r * t.sin())
                })
                .collect();
            chart.draw_series(LineSeries::new(ring, color)).map_err(plot_err)?;
        }
        finish(&mut chart, &root)?;
    }
    murmur_language::files::replace_named(path, svg.as_bytes())
}

/// Draw the legend and render.
fn finish<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    root: &DrawingArea<DB, plotters::coord::Shift>,
) -> anyhow::Result<()> {
    chart
        .configure_series_labels()
        .border_style(BLACK)
        .background_style(WHITE)
        .draw()
        .map_err(plot_err)?;
    root.present().map_err(plot_err)
}

fn plot_err<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow::anyhow!("drawing a plot: {e:?}")
}
