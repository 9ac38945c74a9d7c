//! The sweep's plot: error against run time (every point) beside error against gates (the
//! hardware), both on log scales, each front drawn as a line through its points, which are
//! numbered as in the table. One file, PNG or SVG by its extension, written atomically; the
//! font and palette are those of the accuracy plots.

use super::{Point, Sweep};
use crate::accuracy::plot::{plot_error, register_font, Area, FONT, PALETTE};
use crate::error::{Error, Result};
use crate::output::atomic;
use plotters::prelude::*;
use std::path::Path;

/// Size of the plot, in pixels.
const SIZE: (u32, u32) = (1800, 800);
/// Errors below this are drawn at it (a log axis has no 0).
const ERROR_FLOOR: f64 = 1e-9;

/// The kinds of file the plot can be.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Png,
    Svg,
}

fn kind(path: &Path) -> Result<Kind> {
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("png") => Ok(Kind::Png),
        Some("svg") => Ok(Kind::Svg),
        _ => {
            Err(Error::new("the plot must be a .png or .svg file")
                .in_file(path.display().to_string()))
        }
    }
}

/// Fails before any work if the plot cannot be written to `path`: a name ending in .png or
/// .svg, in a folder that exists.
pub fn check_path(path: &Path) -> Result<()> {
    kind(path)?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    if dir.is_dir() {
        Ok(())
    } else {
        Err(
            Error::new(format!("the folder {} does not exist", dir.display()))
                .in_file(path.display().to_string()),
        )
    }
}

/// Writes the plot of `sweep` to `path`.
pub fn write(path: &Path, sweep: &Sweep) -> Result<()> {
    register_font();
    match kind(path)? {
        Kind::Png => {
            let mut rgb = vec![0u8; (SIZE.0 * SIZE.1 * 3) as usize];
            {
                let root = BitMapBackend::with_buffer(&mut rgb, SIZE).into_drawing_area();
                draw(&root, sweep)?;
                root.present().map_err(plot_error)?;
            }
            let mut bytes = Vec::new();
            {
                let mut encoder = png::Encoder::new(&mut bytes, SIZE.0, SIZE.1);
                encoder.set_color(png::ColorType::Rgb);
                encoder.set_depth(png::BitDepth::Eight);
                let mut writer = encoder.write_header().map_err(plot_error)?;
                writer.write_image_data(&rgb).map_err(plot_error)?;
            }
            atomic::write(path, &bytes)
        }
        Kind::Svg => {
            let mut text = String::new();
            {
                let root = SVGBackend::with_string(&mut text, SIZE).into_drawing_area();
                draw(&root, sweep)?;
                root.present().map_err(plot_error)?;
            }
            atomic::write(path, text.as_bytes())
        }
    }
}

fn draw<DB: DrawingBackend>(root: &Area<DB>, sweep: &Sweep) -> Result<()> {
    root.fill(&WHITE).map_err(plot_error)?;
    let panels = root.split_evenly((1, 2));
    let time = |p: &Point| p.time.as_ref().map(|t| t.median);
    // One error axis for both panels, so that they read side by side.
    let errors = log_range(sweep.points.iter().map(|p| p.error().max(ERROR_FLOOR)));
    let gates = |p: &Point| p.cost.as_ref().map(|c| c.gates);
    scatter(
        &panels[0],
        "error against run time (the front: no point both faster and more accurate)",
        "run time per result, ns (hardware: the kernel, one thread; methods: the function)",
        &sweep.points,
        time,
        errors.clone(),
        |p| p.front_time,
    )?;
    let hardware: Vec<Point> = sweep
        .points
        .iter()
        .filter(|p| p.cost.is_some())
        .cloned()
        .collect();
    scatter(
        &panels[1],
        "error against area (the front: no design both smaller and more accurate)",
        "gates (NAND2 equivalents, glint's cost model; ROM storage apart)",
        &hardware,
        gates,
        errors,
        |p| p.front_gates,
    )?;
    Ok(())
}

/// A range on a log axis around `values`, a little beyond both ends and at least a decade
/// wide (so that the axis has labelled ticks).
fn log_range(values: impl Iterator<Item = f64>) -> std::ops::Range<f64> {
    let (lo, hi) = values
        .filter(|v| v.is_finite() && *v > 0.0)
        .fold((f64::INFINITY, 0.0f64), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if !lo.is_finite() {
        return 1.0..10.0;
    }
    let (lo, hi) = (lo / 1.6, hi * 1.6);
    let widen = (10.0 / (hi / lo)).max(1.0).sqrt();
    lo / widen..hi * widen
}

fn scatter<DB: DrawingBackend>(
    area: &Area<DB>,
    title: &str,
    x_desc: &str,
    points: &[Point],
    x_of: impl Fn(&Point) -> Option<f64>,
    y_range: std::ops::Range<f64>,
    on_front: impl Fn(&Point) -> bool,
) -> Result<()> {
    let placed: Vec<(&Point, f64, f64)> = points
        .iter()
        .filter_map(|p| x_of(p).map(|x| (p, x, p.error().max(ERROR_FLOOR))))
        .filter(|(_, x, _)| x.is_finite() && *x > 0.0)
        .collect();
    let x_range = log_range(placed.iter().map(|&(_, x, _)| x));
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FONT, 20))
        .margin(14)
        .x_label_area_size(50)
        .y_label_area_size(80)
        .build_cartesian_2d(x_range.log_scale(), y_range.log_scale())
        .map_err(plot_error)?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc("largest relative error where cos^n ≥ 0.75")
        .y_label_formatter(&|v| {
            if *v >= 1e-4 {
                format!("{:.2} %", v * 100.0)
            } else {
                format!("{v:.0e}")
            }
        })
        .x_labels(8)
        .x_label_formatter(&|v| {
            let text = format!("{v:.2}");
            text.trim_end_matches('0').trim_end_matches('.').to_string()
        })
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 16))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(plot_error)?;
    let hardware = PALETTE[0];
    let method = PALETTE[1];
    let front = PALETTE[3];
    let is_hardware = |p: &Point| p.cost.is_some();
    chart
        .draw_series(
            placed
                .iter()
                .filter(|(p, _, _)| is_hardware(p))
                .map(|&(_, x, y)| Circle::new((x, y), 5, hardware.mix(0.8).filled())),
        )
        .map_err(plot_error)?
        .label("generated hardware (glint sweep)")
        .legend(move |(x, y)| Circle::new((x + 10, y), 5, hardware.filled()));
    if placed.iter().any(|(p, _, _)| !is_hardware(p)) {
        chart
            .draw_series(
                placed
                    .iter()
                    .filter(|(p, _, _)| !is_hardware(p))
                    .map(|&(_, x, y)| TriangleMarker::new((x, y), 7, method.filled())),
            )
            .map_err(plot_error)?
            .label("reference methods (f64 functions; powf in f32)")
            .legend(move |(x, y)| TriangleMarker::new((x + 10, y), 7, method.filled()));
    }
    let mut front_points: Vec<(f64, f64, usize)> = placed
        .iter()
        .filter(|(p, _, _)| on_front(p))
        .map(|&(p, x, y)| (x, y, p.index))
        .collect();
    front_points.sort_by(|a, b| a.0.total_cmp(&b.0).then(b.1.total_cmp(&a.1)));
    // The front as a staircase: each point is the best error up to the next one's cost.
    let mut stairs = Vec::new();
    for (i, &(x, y, _)) in front_points.iter().enumerate() {
        if i > 0 {
            stairs.push((x, front_points[i - 1].1));
        }
        stairs.push((x, y));
    }
    chart
        .draw_series(LineSeries::new(stairs, front.stroke_width(2)))
        .map_err(plot_error)?
        .label("Pareto front")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], front.stroke_width(3)));
    chart
        .draw_series(front_points.iter().map(|&(x, y, index)| {
            EmptyElement::at((x, y))
                + Circle::new((0, 0), 8, front.stroke_width(2))
                + Text::new(format!("#{index}"), (9, -18), (FONT, 14).into_font())
        }))
        .map_err(plot_error)?;
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.4))
        .label_font((FONT, 15))
        // Fast (or small) and accurate: the corner no point reaches.
        .position(SeriesLabelPosition::LowerLeft)
        .draw()
        .map_err(plot_error)?;
    Ok(())
}
