//! An executed job's figures as SVG: the normal force of every strip over time (paper
//! Fig. 7) and the powder map before and after with the obstacles' moves (paper
//! Fig. 8), as `cargo xtask eval-wipe` and `execute` write them.

use crate::bed::Testbed;
use crate::exec::{ExecResult, StripLog};
use anyhow::{Result, anyhow};
use nalgebra::{Point2, Vector2};
use plotters::prelude::*;
use std::path::Path;
use tamp_core::Pose;

fn err<E: std::fmt::Display>(e: E) -> anyhow::Error {
    anyhow!("plot: {e}")
}

/// Fig. 7: the true normal force of `strips` (of one or many trials) against the time
/// since touch-down, with the target and its +/- 1 N band.
pub fn force(path: &Path, title: &str, strips: &[&StripLog], target: f64) -> Result<()> {
    let root = SVGBackend::new(path, (1000, 480)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let t_max = strips
        .iter()
        .filter_map(|s| s.t.last().map(|t| t - s.t_touchdown))
        .fold(1.0, f64::max);
    let f_top = strips
        .iter()
        .flat_map(|s| s.force.iter().copied())
        .fold(target * 1.3, f64::max)
        .min(target * 3.0);
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(-0.5..t_max, -0.5..f_top)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("time since touch-down (s)")
        .y_desc("normal force (N)")
        .draw()
        .map_err(err)?;
    chart
        .draw_series(std::iter::once(Rectangle::new(
            [(-0.5, target - 1.0), (t_max, target + 1.0)],
            RGBColor(230, 240, 255).filled(),
        )))
        .map_err(err)?
        .label(format!("{target} +/- 1 N"))
        .legend(|(x, y)| {
            Rectangle::new(
                [(x, y - 5), (x + 20, y + 5)],
                RGBColor(200, 215, 255).filled(),
            )
        });
    for (k, s) in strips.iter().enumerate() {
        let color = Palette99::pick(k).to_rgba();
        let series = chart
            .draw_series(LineSeries::new(
                // every 5th control tick (200 Hz) keeps the file light
                s.t.iter()
                    .zip(&s.force)
                    .step_by(5)
                    .map(|(t, f)| (t - s.t_touchdown, *f)),
                color.stroke_width(1),
            ))
            .map_err(err)?;
        if strips.len() <= 6 {
            series
                .label(format!("strip {}", s.strip))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(err)?;
    root.present().map_err(err)?;
    Ok(())
}

fn corners(pose: &Pose, size: &nalgebra::Vector3<f64>) -> Vec<(f64, f64)> {
    [
        (-1.0, -1.0),
        (1.0, -1.0),
        (1.0, 1.0),
        (-1.0, 1.0),
        (-1.0, -1.0),
    ]
    .iter()
    .map(|(u, v)| {
        let p = pose * nalgebra::Point3::new(u * size.x / 2.0, v * size.y / 2.0, 0.0);
        (p.x, p.y)
    })
    .collect()
}

/// The colour of a cell with `d` of its powder left (0 clean, 1 as spread).
fn dirt_colour(d: f64) -> RGBColor {
    let shade = |a: f64, b: f64| (a + (b - a) * d.clamp(0.0, 1.0)) as u8;
    RGBColor(shade(255.0, 200.0), shade(255.0, 40.0), shade(255.0, 160.0))
}

/// Fig. 8: the powder left on the region before and after one trial, the obstacles
/// where they started (left) and ended (right), each move drawn as an arrow; a colour
/// bar and a legend under the title; metres on both axes drawn to the same scale.
pub fn powder(path: &Path, title: &str, bed: &Testbed, r: &ExecResult) -> Result<()> {
    let root = SVGBackend::new(path, (1100, 800)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let (top, rest) = root.split_vertically(80);
    let (title_area, legend) = top.split_vertically(40);
    title_area.titled(title, ("sans-serif", 20)).map_err(err)?;
    // colour bar: the share of its powder a cell has left
    let (x0, bar_w, y0, bar_h, n) = (330, 300, 8, 16, 30);
    for k in 0..n {
        let d = k as f64 / (n - 1) as f64;
        let x = x0 + bar_w * k / n;
        legend
            .draw(&Rectangle::new(
                [(x, y0), (x + bar_w / n + 1, y0 + bar_h)],
                dirt_colour(d).filled(),
            ))
            .map_err(err)?;
    }
    legend
        .draw(&Rectangle::new([(x0, y0), (x0 + bar_w, y0 + bar_h)], BLACK))
        .map_err(err)?;
    let font = ("sans-serif", 14).into_font();
    for (x, t) in [
        (x0 - 150, "powder left: clean 0"),
        (x0 + bar_w + 8, "1 as spread"),
        (x0 + bar_w + 120, "black: obstacles, blue: their moves"),
    ] {
        legend
            .draw(&Text::new(t, (x, y0 + 2), font.clone()))
            .map_err(err)?;
    }
    let panels = rest.split_evenly((1, 2));
    let s = &bed.scene;
    let (cx, cy) = (s.surface.center[0], s.surface.center[1]);
    // the plot area of a panel (less its margins, label areas and caption), and the
    // surface in it at one scale for both axes
    let (pw, ph) = panels[0].dim_in_pixel();
    let (w, h) = (
        (f64::from(pw) - 20.0 - 45.0).max(1.0),
        (f64::from(ph) - 20.0 - 30.0 - 25.0).max(1.0),
    );
    let scale = (s.surface.size[0] / w).max(s.surface.size[1] / h);
    let (hx, hy) = (scale * w / 2.0, scale * h / 2.0);
    let (ax, ay) = s.region_axes();
    let (ax, ay) = (Vector2::new(ax.x, ax.y), Vector2::new(ay.x, ay.y));
    for (k, panel) in panels.iter().enumerate() {
        let (map, poses, label) = if k == 0 {
            (&r.powder_before, &r.obstacles_before, "before")
        } else {
            (
                &r.powder_after,
                &r.obstacles_after,
                "after (obstacles lifted off)",
            )
        };
        let mut chart = ChartBuilder::on(panel)
            .caption(
                format!(
                    "{label}: {:.2} % wiped, {:.2} % removed",
                    map.coverage_pct(),
                    map.removal_pct()
                ),
                ("sans-serif", 15),
            )
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(45)
            .build_cartesian_2d((cx - hx)..(cx + hx), (cy - hy)..(cy + hy))
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("world x (m)")
            .y_desc("world y (m)")
            .disable_mesh()
            .draw()
            .map_err(err)?;
        // the map, 3 x 3 cells per drawn square (a lighter file, same picture)
        let (nx, ny) = map.shape();
        let c = map.cell_size();
        let step = 3;
        let mut cells = Vec::new();
        for j in (0..ny).step_by(step) {
            for i in (0..nx).step_by(step) {
                let mut d = 0.0;
                let mut n = 0.0;
                for jj in j..(j + step).min(ny) {
                    for ii in i..(i + step).min(nx) {
                        d += map.dirt(ii, jj).unwrap_or(0.0);
                        n += 1.0;
                    }
                }
                let d = d / n;
                let p: Point2<f64> = map.cell_centre(i, j);
                let lo = p - ax * (c / 2.0) - ay * (c / 2.0);
                let hi = lo + ax * (c * step as f64) + ay * (c * step as f64);
                cells.push(Rectangle::new(
                    [(lo.x, lo.y), (hi.x, hi.y)],
                    dirt_colour(d).filled(),
                ));
            }
        }
        chart.draw_series(cells).map_err(err)?;
        for (pose, (_, size)) in poses.iter().zip(&r.obstacle_boxes) {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    corners(pose, size),
                    BLACK.stroke_width(2),
                )))
                .map_err(err)?;
        }
        if k == 1 {
            for m in &r.moves {
                let (a, b) = ((m.from[0], m.from[1]), (m.to[0], m.to[1]));
                let d = Vector2::new(b.0 - a.0, b.1 - a.1);
                let len = d.norm();
                if len < 1e-6 {
                    continue;
                }
                let u = d / len;
                let n = Vector2::new(-u.y, u.x);
                let head = 0.015;
                let tip = Vector2::new(b.0, b.1);
                let l = tip - u * head + n * (head / 2.0);
                let rr = tip - u * head - n * (head / 2.0);
                chart
                    .draw_series([
                        PathElement::new(vec![a, b], BLUE.stroke_width(2)),
                        PathElement::new(vec![(l.x, l.y), b, (rr.x, rr.y)], BLUE.stroke_width(2)),
                    ])
                    .map_err(err)?;
            }
        }
    }
    root.present().map_err(err)?;
    Ok(())
}
