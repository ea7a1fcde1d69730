//! The SVG plots: log-log lines, solid with points for measurements, dashed for formulas.

use std::path::Path;

use plotters::prelude::*;
use serde_json::Value;

use crate::format::{fmt_bytes, fmt_ns, fmt_p};

/// Named points of one line.
pub(crate) type Series = (String, Vec<(f64, f64)>);

/// One axis of a plot: its label, how its ticks print, and the margin (a factor) left
/// beyond the data on the log scale.
struct Axis<'a> {
    label: &'a str,
    ticks: &'a dyn Fn(&f64) -> String,
    margin: f64,
}

fn draw_err<E: std::fmt::Debug>(e: E) -> String {
    format!("plot: {e:?}")
}

/// Time per operation against p, one line per index.
pub(crate) fn plot_time(
    path: &Path,
    title: &str,
    unit: &str,
    series: &[Series],
) -> Result<(), String> {
    let ylabel = format!("time {unit}");
    let x = Axis {
        label: "p (objects)",
        ticks: &|x| fmt_p(*x),
        margin: 1.3,
    };
    let y = Axis {
        label: &ylabel,
        ticks: &|y| fmt_ns(*y),
        margin: 1.5,
    };
    plot_log_log(path, title, &x, &y, series, &[])
}

/// Memory against M: measured BM, SS, RM beside the paper's formulas (dashed).
pub(crate) fn plot_memory(path: &Path, scene: &str, rows: &[Value]) -> Result<(), String> {
    let pick = |k: &str| -> Vec<(f64, f64)> {
        rows.iter()
            .filter_map(|r| Some((r["m"].as_f64()?, r[k].as_f64()?)))
            .collect()
    };
    let formula = |k: &str| -> Vec<(f64, f64)> {
        rows.iter()
            .filter_map(|r| Some((r["m"].as_f64()?, r["bm"][k].as_f64()?)))
            .collect()
    };
    let measured = [
        ("BM measured".to_string(), pick("bm_bytes")),
        ("SS measured".to_string(), pick("ss_bytes")),
        ("RM measured".to_string(), pick("rm_bytes")),
    ];
    let formulas = [
        ("M_BM = k·M·p/8".to_string(), formula("formula_bm")),
        ("M_SS = 4·M^k·(pq+2)".to_string(), formula("formula_ss")),
        ("M_RM = p·M^k/8".to_string(), formula("formula_rm")),
    ];
    let x = Axis {
        label: "M (slices per axis)",
        ticks: &|x| format!("{x:.0}"),
        margin: 1.2,
    };
    let y = Axis {
        label: "bytes",
        ticks: &|y| fmt_bytes(*y),
        margin: 2.0,
    };
    let title = format!("Memory vs M ({scene})");
    plot_log_log(path, &title, &x, &y, &measured, &formulas)
}

/// A log-log plot of `solid` lines (with a dot at each point) and `dashed` lines; empty
/// series are left out. A range of one value is widened to a factor of two.
fn plot_log_log(
    path: &Path,
    title: &str,
    x: &Axis<'_>,
    y: &Axis<'_>,
    solid: &[Series],
    dashed: &[Series],
) -> Result<(), String> {
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(px, py) in solid.iter().chain(dashed).flat_map(|(_, p)| p.iter()) {
        if px > 0.0 && py > 0.0 {
            x0 = x0.min(px);
            x1 = x1.max(px);
            y0 = y0.min(py);
            y1 = y1.max(py);
        }
    }
    if x0 > x1 || y0 > y1 {
        return Ok(()); // no positive point: nothing to draw on a log scale
    }
    if x0 == x1 {
        x1 = x0 * 2.0;
    }
    if y0 == y1 {
        y1 = y0 * 2.0;
    }
    let root = SVGBackend::new(path, (900, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(draw_err)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(80)
        .build_cartesian_2d(
            (x0 / x.margin..x1 * x.margin).log_scale(),
            (y0 / y.margin..y1 * y.margin).log_scale(),
        )
        .map_err(draw_err)?;
    chart
        .configure_mesh()
        .x_desc(x.label)
        .y_desc(y.label)
        .x_label_formatter(x.ticks)
        .y_label_formatter(y.ticks)
        .draw()
        .map_err(draw_err)?;
    let lines = solid.iter().map(|s| (s, false)).enumerate();
    let dashes = dashed.iter().map(|s| (s, true)).enumerate();
    for (i, ((name, pts), is_dashed)) in lines.chain(dashes) {
        if pts.is_empty() {
            continue;
        }
        let color = Palette99::pick(i).to_rgba();
        let width = if is_dashed { 1 } else { 2 };
        let points = pts.iter().copied();
        let drawn = if is_dashed {
            let line = DashedLineSeries::new(points, 6, 4, color.stroke_width(width));
            chart.draw_series(line)
        } else {
            chart.draw_series(LineSeries::new(points, color.stroke_width(width)))
        };
        drawn
            .map_err(draw_err)?
            .label(name.as_str())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(width))
            });
        if !is_dashed {
            chart
                .draw_series(pts.iter().map(|&p| Circle::new(p, 3, color.filled())))
                .map_err(draw_err)?;
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperLeft)
        .draw()
        .map_err(draw_err)?;
    root.present().map_err(draw_err)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp_svg(name: &str) -> std::path::PathBuf {
        std::env::temp_dir().join(format!("slicemask-{name}-{}.svg", std::process::id()))
    }

    #[test]
    fn memory_plot_draws_measured_and_formula_lines() {
        let rows: Vec<Value> = [4.0, 8.0, 16.0]
            .iter()
            .map(|&m: &f64| {
                serde_json::json!({
                    "m": m, "bm_bytes": 100.0 * m, "ss_bytes": 50.0 * m * m, "rm_bytes": 10.0 * m * m * m,
                    "bm": { "formula_bm": 90.0 * m, "formula_ss": 40.0 * m * m, "formula_rm": 12.0 * m * m * m },
                })
            })
            .collect();
        let path = temp_svg("memory");
        plot_memory(&path, "test", &rows).unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        std::fs::remove_file(&path).unwrap();
        for label in [
            "Memory vs M (test)",
            "BM measured",
            "SS measured",
            "RM measured",
            "M_BM = k·M·p/8",
            "M_SS = 4·M^k·(pq+2)",
            "M_RM = p·M^k/8",
        ] {
            assert!(svg.contains(label), "{label} missing from the plot");
        }
    }

    #[test]
    fn nothing_positive_draws_nothing() {
        let path = temp_svg("empty");
        let empty = [("none".to_string(), vec![(0.0, 1.0)])];
        plot_time(&path, "empty", "per query", &empty).unwrap();
        assert!(!path.exists());
        // One point only: the range is widened and the plot drawn.
        let one = [("one".to_string(), vec![(64.0, 10.0)])];
        plot_time(&path, "one point", "per query", &one).unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        std::fs::remove_file(&path).unwrap();
        assert!(svg.contains("one point"));
    }
}
