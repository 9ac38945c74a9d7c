//! Plots of accuracy, each as PNG and SVG: the relative error of the 2^x approximations against x
//! (the paper's Fig. 3 and Fig. 4), the error of each cos^n method against the angle for several
//! n, the highlight's profile under each method, and, for a cos^n pipeline, its error over
//! (cos, n) as a heat map and its worst highlight error for every n.
//!
//! Text is set in DejaVu Sans (embedded), so a plot looks the same on every machine; files are
//! written through [`crate::output::atomic`].

use super::{HeatRow, Report, HEAT_BINS, HEAT_OCTAVES};
use crate::error::{Error, Result};
use crate::metrics::{HIGHLIGHT, VISIBLE};
use crate::netlist::Netlist;
use crate::output::atomic;
use crate::reference::minimax::{fit_exp2, ErrorKind, FitRequest};
use crate::reference::models;
use crate::reference::Function;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// The n whose whole slice the sweep keeps for profile plots.
pub const PROFILE_N: [f64; 5] = [1.0, 10.0, 50.0, 200.0, 1000.0];
/// The n drawn in the per-method panels.
const PANEL_N: [f64; 4] = [10.0, 50.0, 200.0, 1000.0];
/// Size of every plot, in pixels.
const SIZE: (u32, u32) = (1400, 900);
/// The font family plots use.
pub(crate) const FONT: &str = "sans-serif";

/// Makes the plot folder `dir` (and its parents) before any work; fails if it cannot be one.
pub fn prepare_dir(dir: &Path) -> Result<()> {
    atomic::ensure_dir(dir)
}

pub(crate) fn register_font() {
    static DONE: OnceLock<()> = OnceLock::new();
    DONE.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular())
            .map_err(|_| ())
            .expect("DejaVu Sans is a valid font");
    });
}

pub(crate) fn plot_error<E: std::fmt::Debug>(e: E) -> Error {
    Error::new(format!("cannot draw the plot: {e:?}"))
}

pub(crate) type Area<DB> = DrawingArea<DB, Shift>;

/// Draws one figure twice, into PNG and SVG: the body is written once.
macro_rules! figure {
    ($dir:expr, $stem:expr, |$area:ident| $body:expr) => {
        render(
            $dir,
            $stem,
            |$area: &Area<BitMapBackend<'_>>| -> Result<()> { $body },
            |$area: &Area<SVGBackend<'_>>| -> Result<()> { $body },
        )
    };
}

/// Writes `<dir>/<stem>.png` and `.svg`, drawn by `png` and `svg` (the same drawing).
fn render(
    dir: &Path,
    stem: &str,
    png: impl Fn(&Area<BitMapBackend<'_>>) -> Result<()>,
    svg: impl Fn(&Area<SVGBackend<'_>>) -> Result<()>,
) -> Result<Vec<PathBuf>> {
    register_font();
    let png_path = dir.join(format!("{stem}.png"));
    let svg_path = dir.join(format!("{stem}.svg"));
    let mut rgb = vec![0u8; (SIZE.0 * SIZE.1 * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(plot_error)?;
        png(&root)?;
        root.present().map_err(plot_error)?;
    }
    let mut png_bytes = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut png_bytes, SIZE.0, SIZE.1);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header().map_err(plot_error)?;
        writer.write_image_data(&rgb).map_err(plot_error)?;
    }
    atomic::write(&png_path, &png_bytes)?;
    let mut svg_text = String::new();
    {
        let root = SVGBackend::with_string(&mut svg_text, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(plot_error)?;
        svg(&root)?;
        root.present().map_err(plot_error)?;
    }
    atomic::write(&svg_path, svg_text.as_bytes())?;
    Ok(vec![png_path, svg_path])
}

/// A named curve.
struct Curve {
    label: String,
    points: Vec<(f64, f64)>,
    color: RGBColor,
    width: u32,
}

pub(crate) const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

fn curve(i: usize, label: impl Into<String>, points: Vec<(f64, f64)>) -> Curve {
    Curve {
        label: label.into(),
        points,
        color: PALETTE[i % PALETTE.len()],
        width: 2,
    }
}

/// A line chart of curves with a legend.
#[allow(clippy::too_many_arguments)]
fn line_chart<DB: DrawingBackend>(
    area: &Area<DB>,
    title: &str,
    x_desc: &str,
    y_desc: &str,
    x: std::ops::Range<f64>,
    y: std::ops::Range<f64>,
    curves: &[Curve],
    marks: &[f64],
    legend: SeriesLabelPosition,
) -> Result<()> {
    let mut chart = ChartBuilder::on(area)
        .caption(
            title,
            (FONT, if title.chars().count() > 40 { 22 } else { 20 }),
        )
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(x.clone(), y.clone())
        .map_err(plot_error)?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 17))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(plot_error)?;
    for &m in marks {
        chart
            .draw_series(LineSeries::new(
                vec![(x.start, m), (x.end, m)],
                BLACK.mix(0.5).stroke_width(1),
            ))
            .map_err(plot_error)?;
    }
    if x_desc.starts_with('λ') {
        // The highlight's edge, cos^n = 0.75, for large n.
        chart
            .draw_series(LineSeries::new(
                vec![(HIGHLIGHT_EDGE, y.start), (HIGHLIGHT_EDGE, y.end)],
                BLACK.mix(0.35).stroke_width(1),
            ))
            .map_err(plot_error)?;
    }
    for c in curves {
        let color = c.color;
        chart
            .draw_series(LineSeries::new(
                c.points.iter().map(|&(a, b)| (a, b.clamp(y.start, y.end))),
                color.stroke_width(c.width),
            ))
            .map_err(plot_error)?
            .label(c.label.clone())
            .legend(move |(lx, ly)| {
                PathElement::new(vec![(lx, ly), (lx + 24, ly)], color.stroke_width(3))
            });
    }
    if curves.iter().any(|c| !c.label.is_empty()) {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.4))
            .label_font((FONT, 15))
            .position(legend)
            .draw()
            .map_err(plot_error)?;
    }
    Ok(())
}

fn sample(lo: f64, hi: f64, count: usize, f: impl Fn(f64) -> f64) -> Vec<(f64, f64)> {
    (0..=count)
        .map(|i| lo + (hi - lo) * i as f64 / count as f64)
        .map(|x| (x, f(x)))
        .collect()
}

/// Relative error in % of a 2^x approximation.
fn exp2_error(approx: f64, x: f64) -> f64 {
    100.0 * (approx / x.exp2() - 1.0)
}

/// The cos^n methods compared, as (name, function of (t, n)).
type Method = (String, Box<dyn Fn(f64, f64) -> f64>);

fn methods() -> Result<Vec<Method>> {
    let table = models::paper_table();
    let refit = models::paper_refitted();
    let reduced = models::range_reduced(2, ErrorKind::Relative, true).map_err(Error::new)?;
    Ok(vec![
        (
            "Schlick".to_string(),
            Box::new(models::schlick) as Box<dyn Fn(f64, f64) -> f64>,
        ),
        ("Lyon, k = 3".into(), Box::new(|t, n| models::lyon(t, n, 3))),
        ("Lyon, k = 4".into(), Box::new(|t, n| models::lyon(t, n, 4))),
        (
            "Romanyuk–Chornyi, k = 2".into(),
            Box::new(|t, n| models::romanyuk_chornyi(t, n, 2)),
        ),
        (
            "Romanyuk–Chornyi, k = 4".into(),
            Box::new(|t, n| models::romanyuk_chornyi(t, n, 4)),
        ),
        (
            "Romanyuk–Chornyi, k = 8".into(),
            Box::new(|t, n| models::romanyuk_chornyi(t, n, 8)),
        ),
        (
            "paper: eq. (2) as printed".into(),
            Box::new(move |t, n| table.cos_pow(t, n)),
        ),
        (
            "paper: eq. (2) refitted".into(),
            Box::new(move |t, n| refit.cos_pow(t, n)),
        ),
        (
            "range reduction, quadratic".into(),
            Box::new(move |t, n| reduced.cos_pow(t, n)),
        ),
    ])
}

/// λ·√n at cosine t: cos^n λ ≈ exp(−(λ√n)²/2), so one axis serves every n.
fn scaled_angle(t: f64, n: f64) -> f64 {
    t.clamp(-1.0, 1.0).acos() * n.sqrt()
}

/// The cosine at scaled angle `s` for exponent n.
fn cos_at(s: f64, n: f64) -> f64 {
    (s / n.sqrt()).cos()
}

/// λ·√n where cos^n = 1/16 (the end of the visible zone), for large n: √(2 ln 16).
const VISIBLE_END: f64 = 2.355;
/// λ·√n where cos^n = 0.75 (the highlight's edge), for large n: √(2 ln(4/3)).
const HIGHLIGHT_EDGE: f64 = 0.7585;

/// Writes every plot; returns the files written.
pub fn write_all(dir: &Path, net: &Netlist, report: &Report) -> Result<Vec<PathBuf>> {
    let mut written = Vec::new();
    let function = net.reference.as_ref().map(|r| r.function);
    let exp2_slice = (function == Some(Function::Exp2))
        .then(|| report.kept.first())
        .flatten();
    let pipeline_name = report.pipeline.clone();

    // Fig. 3: relative error of 2^x approximations on [−4, 0].
    let table = models::paper_table();
    let refit = models::paper_refitted();
    let free2 =
        models::refitted(&[0.0, -2.0, -4.0], 2, ErrorKind::Relative, false).map_err(Error::new)?;
    let mut joined = FitRequest::new(-2.0, 0.0, 2, ErrorKind::Relative);
    joined.octave = true;
    let joined = fit_exp2(&joined).map_err(Error::new)?;
    let joined_eval = |x: f64| {
        let k = if x > -2.0 { 0.0 } else { 2.0 };
        joined.eval(x + k) / 4f64.powf(k / 2.0)
    };
    let reduced = models::range_reduced(2, ErrorKind::Relative, true).map_err(Error::new)?;
    let mut fig3 = vec![
        curve(
            0,
            "eq. (2) as printed (5 lines)",
            sample(-4.0 + 1e-9, 0.0, 4000, |x| exp2_error(table.eval(x), x)),
        ),
        curve(
            1,
            "eq. (2) refitted, minimax (5 lines)",
            sample(-4.0 + 1e-9, 0.0, 4000, |x| exp2_error(refit.eval(x), x)),
        ),
        curve(
            2,
            "2 quadratics, minimax each",
            sample(-4.0 + 1e-9, 0.0, 4000, |x| exp2_error(free2.eval(x), x)),
        ),
        curve(
            3,
            "2 quadratics, joined (exp2_cheb2)",
            sample(-4.0 + 1e-9, 0.0, 4000, |x| exp2_error(joined_eval(x), x)),
        ),
        curve(
            5,
            "range reduction, quadratic (exp2_rangered)",
            sample(-4.0 + 1e-9, 0.0, 4000, |x| exp2_error(reduced.eval(x), x)),
        ),
    ];
    if let Some(s) = exp2_slice {
        fig3.push(curve(
            6,
            format!("{pipeline_name}, bit-exact"),
            s.inner
                .iter()
                .zip(&s.output)
                .filter(|(&x, _)| x >= -4.0)
                .map(|(&x, &y)| (x, exp2_error(y, x)))
                .collect(),
        ));
    }
    written.extend(figure!(dir, "exp2_error_fig3", |area| {
        line_chart(
            area,
            "Relative error of 2^x approximations on [−4, 0] (the paper's Fig. 3)",
            "x",
            "relative error (%)",
            -4.0..0.0,
            -4.5..4.5,
            &fig3,
            &[0.0],
            SeriesLabelPosition::LowerRight,
        )
    })?);

    // Fig. 4: one polynomial on [−1, 0], for range reduction.
    let quad = fit_exp2(&FitRequest::new(-1.0, 0.0, 2, ErrorKind::Relative)).map_err(Error::new)?;
    let mut oct = FitRequest::new(-1.0, 0.0, 2, ErrorKind::Relative);
    oct.octave = true;
    let oct = fit_exp2(&oct).map_err(Error::new)?;
    let cubic =
        fit_exp2(&FitRequest::new(-1.0, 0.0, 3, ErrorKind::Relative)).map_err(Error::new)?;
    let line = fit_exp2(&FitRequest::new(-1.0, 0.0, 1, ErrorKind::Relative)).map_err(Error::new)?;
    let fig4 = vec![
        curve(
            0,
            format!("line, minimax ({:.2} %)", 100.0 * line.max_error),
            sample(-1.0, 0.0, 2000, |x| exp2_error(line.eval(x), x)),
        ),
        curve(
            1,
            format!("quadratic, minimax ({:.3} %)", 100.0 * quad.max_error),
            sample(-1.0, 0.0, 2000, |x| exp2_error(quad.eval(x), x)),
        ),
        curve(
            2,
            format!(
                "quadratic, octaves joined: exp2_rangered ({:.3} %)",
                100.0 * oct.max_error
            ),
            sample(-1.0, 0.0, 2000, |x| exp2_error(oct.eval(x), x)),
        ),
        curve(
            3,
            format!(
                "cubic, minimax: exp2_cubic ({:.4} %)",
                100.0 * cubic.max_error
            ),
            sample(-1.0, 0.0, 2000, |x| exp2_error(cubic.eval(x), x)),
        ),
    ];
    written.extend(figure!(dir, "exp2_error_fig4", |area| {
        line_chart(
            area,
            "Relative error of one polynomial for 2^x on [−1, 0] (the paper's Fig. 4)",
            "x",
            "relative error (%)",
            -1.0..0.0,
            -0.35..0.35,
            &fig4,
            &[0.0],
            SeriesLabelPosition::LowerRight,
        )
    })?);

    // A 2^x pipeline's own error: relative where 2^x >= 2^−6 (below that the output is a few
    // LSBs and its relative error says little), absolute in output LSBs over the whole range.
    if let Some(s) = exp2_slice {
        let lo = s.inner.first().copied().unwrap_or(-8.0);
        let lsb = net.outputs[0].format.lsb();
        let relative: Vec<(f64, f64)> = s
            .inner
            .iter()
            .zip(&s.output)
            .filter(|(&x, _)| x >= -6.0)
            .map(|(&x, &y)| (x, exp2_error(y, x)))
            .collect();
        let absolute: Vec<(f64, f64)> = s
            .inner
            .iter()
            .zip(&s.output)
            .map(|(&x, &y)| (x, (y - x.exp2()) / lsb))
            .collect();
        let span = |points: &[(f64, f64)], least: f64| {
            points.iter().map(|p| p.1.abs()).fold(least, f64::max) * 1.15
        };
        let (rel_span, abs_span) = (span(&relative, 0.01), span(&absolute, 1.0));
        written.extend(figure!(dir, "pipeline_exp2_error", |area| {
            let panels = area.split_evenly((2, 1));
            line_chart(
                &panels[0],
                &format!("{pipeline_name}: relative error at every x code (bit-exact)"),
                "x",
                "relative error (%)",
                -6.0..0.0,
                -rel_span..rel_span,
                &[curve(0, "", relative.clone())],
                &[0.0],
                SeriesLabelPosition::LowerRight,
            )?;
            line_chart(
                &panels[1],
                "… and absolute error in output LSBs over the whole range",
                "x",
                "error (LSB)",
                lo..0.0,
                -abs_span..abs_span,
                &[curve(1, "", absolute.clone())],
                &[0.0],
                SeriesLabelPosition::LowerRight,
            )
        })?);
    }

    // Error against the angle, one panel per method, curves for several n.
    let mut all_methods = methods()?;
    let pipeline_slices: Vec<(f64, Vec<(f64, f64)>)> = if function == Some(Function::CosPow) {
        report
            .kept
            .iter()
            .map(|k| {
                (
                    k.outer,
                    k.inner
                        .iter()
                        .copied()
                        .zip(k.output.iter().copied())
                        .collect(),
                )
            })
            .collect()
    } else {
        Vec::new()
    };
    let method_count = all_methods.len() + usize::from(!pipeline_slices.is_empty());
    written.extend(figure!(dir, "cosn_error_vs_angle", |area| {
        let cols = 4;
        let rows = method_count.div_ceil(cols);
        let panels = area.split_evenly((rows, cols));
        for (i, (name, method)) in all_methods.iter().enumerate() {
            let curves: Vec<Curve> = PANEL_N
                .iter()
                .enumerate()
                .map(|(j, &n)| {
                    curve(
                        j,
                        format!("n = {n}"),
                        sample(0.0, VISIBLE_END, 600, |s| {
                            let t = cos_at(s, n);
                            100.0 * (method(t, n) / t.powf(n) - 1.0)
                        }),
                    )
                })
                .collect();
            line_chart(
                &panels[i],
                name,
                "λ·√n (rad)",
                "rel. error (%)",
                0.0..VISIBLE_END,
                -15.0..15.0,
                &curves,
                &[0.0],
                SeriesLabelPosition::UpperLeft,
            )?;
        }
        if !pipeline_slices.is_empty() {
            let curves: Vec<Curve> = pipeline_slices
                .iter()
                .filter(|(n, _)| PANEL_N.contains(n))
                .enumerate()
                .map(|(j, (n, points))| {
                    curve(
                        j,
                        format!("n = {n}"),
                        points
                            .iter()
                            .filter(|(t, _)| *t > 0.0 && scaled_angle(*t, *n) <= VISIBLE_END)
                            .map(|&(t, y)| (scaled_angle(t, *n), 100.0 * (y / t.powf(*n) - 1.0)))
                            .collect(),
                    )
                })
                .collect();
            line_chart(
                &panels[all_methods.len()],
                &format!("{pipeline_name} (bit-exact)"),
                "λ·√n (rad)",
                "rel. error (%)",
                0.0..VISIBLE_END,
                -15.0..15.0,
                &curves,
                &[0.0],
                SeriesLabelPosition::UpperLeft,
            )?;
        }
        if let Some(note) = panels.get(method_count) {
            let lines = [
                "Relative error, approximation / cos^n − 1, in %,",
                "against λ·√n: cos^n λ ≈ exp(−(λ√n)²/2) for every n,",
                "so one axis serves all n.",
                "",
                "Vertical line: cos^n = 0.75, the highlight's edge.",
                "Right end: cos^n = 1/16, the end of the visible zone.",
                "Errors beyond ±15 % are drawn at the frame.",
            ];
            for (i, line) in lines.iter().enumerate() {
                note.draw(&Text::new(
                    line.to_string(),
                    (20, 40 + 24 * i as i32),
                    (FONT, 16).into_font(),
                ))
                .map_err(plot_error)?;
            }
        }
        Ok(())
    })?);

    // The highlight's profile under each method.
    written.extend(figure!(dir, "cosn_highlight_profile", |area| {
        let panels = area.split_evenly((1, 3));
        for (panel, &n) in panels.iter().zip(&[10.0, 200.0, 1000.0]) {
            let mut exact = curve(
                0,
                "exact cos^n",
                sample(0.0, VISIBLE_END, 600, |s| cos_at(s, n).powf(n)),
            );
            exact.color = RGBColor(170, 170, 170);
            exact.width = 7;
            let mut curves = vec![exact];
            for (i, (name, method)) in all_methods.iter().enumerate() {
                curves.push(curve(
                    i,
                    name.clone(),
                    sample(0.0, VISIBLE_END, 600, |s| method(cos_at(s, n), n)),
                ));
            }
            if let Some((_, points)) = pipeline_slices.iter().find(|(m, _)| *m == n) {
                let mut c = curve(
                    0,
                    format!("{pipeline_name}, bit-exact"),
                    points
                        .iter()
                        .filter(|(t, _)| *t > 0.0 && scaled_angle(*t, n) <= VISIBLE_END)
                        .map(|&(t, y)| (scaled_angle(t, n), y))
                        .collect(),
                );
                c.color = BLACK;
                curves.push(c);
            }
            line_chart(
                panel,
                &format!("n = {n}"),
                "λ·√n (rad)",
                "cos^n",
                0.0..VISIBLE_END,
                0.0..1.05,
                &curves,
                &[HIGHLIGHT, VISIBLE],
                SeriesLabelPosition::UpperRight,
            )?;
        }
        Ok(())
    })?);
    all_methods.clear();

    if function == Some(Function::CosPow) && !report.heat.is_empty() {
        written.extend(figure!(dir, "cosn_error_heatmap", |area| heat_map(
            area, report
        ))?);
        let per_n: Vec<(f64, f64)> = report
            .slices
            .iter()
            .filter(|s| s.outer >= 1.0)
            .map(|s| (s.outer, 100.0 * s.max_rel_highlight))
            .collect();
        let visible: Vec<(f64, f64)> = report
            .slices
            .iter()
            .filter(|s| s.outer >= 1.0)
            .map(|s| (s.outer, 100.0 * s.max_rel_visible))
            .collect();
        let top = |points: &[(f64, f64)]| points.iter().map(|p| p.1).fold(1.0, f64::max) * 1.15;
        let (top_highlight, top_visible) = (top(&per_n), top(&visible));
        written.extend(figure!(dir, "cosn_error_vs_n", |area| {
            let n_max = per_n.last().map_or(1000.0, |p| p.0);
            let panels = area.split_evenly((2, 1));
            line_chart(
                &panels[0],
                &format!("{pipeline_name}: worst relative error where cos^n >= 0.75, each n (codes and ± ½ LSB)"),
                "n",
                "max relative error (%)",
                0.0..n_max,
                0.0..top_highlight,
                &[curve(0, "", per_n.clone())],
                &[1.0],
                SeriesLabelPosition::UpperRight,
            )?;
            line_chart(
                &panels[1],
                "… and where cos^n >= 1/16",
                "n",
                "max relative error (%)",
                0.0..n_max,
                0.0..top_visible,
                &[curve(1, "", visible.clone())],
                &[1.0],
                SeriesLabelPosition::UpperRight,
            )
        })?);
    }
    Ok(written)
}

/// Colour of a relative error on a log scale from 0.001 % to 30 % (a viridis-like ramp).
fn heat_color(error: f64) -> RGBColor {
    const STOPS: [(u8, u8, u8); 6] = [
        (68, 1, 84),
        (59, 82, 139),
        (33, 145, 140),
        (94, 201, 98),
        (253, 231, 37),
        (220, 30, 30),
    ];
    let position = ((100.0 * error).max(1e-3).log10() + 3.0) / (30f64.log10() + 3.0);
    let p = position.clamp(0.0, 1.0) * (STOPS.len() - 1) as f64;
    let i = (p.floor() as usize).min(STOPS.len() - 2);
    let f = p - i as f64;
    let mix = |a: u8, b: u8| (a as f64 + (b as f64 - a as f64) * f).round() as u8;
    RGBColor(
        mix(STOPS[i].0, STOPS[i + 1].0),
        mix(STOPS[i].1, STOPS[i + 1].1),
        mix(STOPS[i].2, STOPS[i + 1].2),
    )
}

/// Rows of the heat map: n from 1 to the largest n measured, log-spaced.
const HEAT_ROWS: usize = 120;

fn heat_map<DB: DrawingBackend>(area: &Area<DB>, report: &Report) -> Result<()> {
    let (main, bar) = area.split_horizontally(SIZE.0 - 170);
    let slices: Vec<(f64, &HeatRow)> = report
        .slices
        .iter()
        .zip(&report.heat)
        .filter(|(s, _)| s.outer >= 1.0)
        .map(|(s, h)| (s.outer, h))
        .collect();
    let n_max = slices.last().map_or(1000.0, |s| s.0).max(2.0);
    let mut chart = ChartBuilder::on(&main)
        .caption(
            format!(
                "{}: relative error where cos^n >= 1/16 (each code and ± ½ LSB; grey: darker)",
                report.pipeline
            ),
            (FONT, 22),
        )
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(-HEAT_OCTAVES..0.0, (1.0..n_max).log_scale())
        .map_err(plot_error)?;
    chart
        .configure_mesh()
        .x_desc("log2(1 − cos)")
        .y_desc("n")
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 17))
        .disable_mesh()
        .draw()
        .map_err(plot_error)?;
    let bins_per_cell = 2;
    let width = HEAT_OCTAVES / HEAT_BINS as f64;
    // Consecutive n that fall in one of HEAT_ROWS log-spaced rows share a row of cells, which
    // spans them (± ½), so rows of small n are each one n and leave no gaps.
    let row_of = |n: f64| ((n.ln() / n_max.ln()) * HEAT_ROWS as f64).floor() as usize;
    let mut groups: Vec<Vec<(f64, &HeatRow)>> = Vec::new();
    for &(n, h) in &slices {
        match groups.last_mut() {
            Some(g) if row_of(g[0].0) == row_of(n) => g.push((n, h)),
            _ => groups.push(vec![(n, h)]),
        }
    }
    let mut cells = Vec::new();
    for group in &groups {
        let n_lo = (group[0].0 - 0.5).max(1.0);
        let n_hi = (group[group.len() - 1].0 + 0.5).min(n_max);
        for col in (0..HEAT_BINS).step_by(bins_per_cell) {
            // None: no cosine code falls in the cell; a negative error: codes, all dark.
            let worst = group
                .iter()
                .flat_map(|(_, h)| h[col..(col + bins_per_cell).min(HEAT_BINS)].iter())
                .filter_map(|e| *e)
                .fold(None, |a: Option<f32>, e| Some(a.map_or(e, |a| a.max(e))));
            let Some(worst) = worst else { continue };
            let color = if worst < 0.0 {
                RGBColor(225, 225, 225)
            } else {
                heat_color(f64::from(worst))
            };
            let x0 = -HEAT_OCTAVES + col as f64 * width;
            let x1 = x0 + width * bins_per_cell as f64;
            cells.push(Rectangle::new([(x0, n_lo), (x1, n_hi)], color.filled()));
        }
    }
    chart.draw_series(cells).map_err(plot_error)?;
    // Where cos^n = 0.75 and 1/16: n = log2(level) / log2(1 − d).
    for (level, label) in [(HIGHLIGHT, "cos^n = 0.75"), (VISIBLE, "cos^n = 1/16")] {
        let points: Vec<(f64, f64)> = (0..=400)
            .map(|i| -HEAT_OCTAVES + HEAT_OCTAVES * i as f64 / 400.0)
            .map(|l| (l, level.log2() / (1.0 - l.exp2()).log2()))
            .filter(|&(_, n)| (1.0..=n_max).contains(&n))
            .collect();
        chart
            .draw_series(LineSeries::new(points.clone(), WHITE.stroke_width(2)))
            .map_err(plot_error)?;
        if let Some(&(x, y)) = points.get(points.len() / 3) {
            chart
                .draw_series(std::iter::once(Text::new(
                    label.to_string(),
                    (x, y),
                    (FONT, 15).into_font().color(&WHITE),
                )))
                .map_err(plot_error)?;
        }
    }
    // The colour bar.
    let mut legend = ChartBuilder::on(&bar)
        .margin_top(60)
        .margin_bottom(57)
        .margin_right(20)
        .y_label_area_size(80)
        .build_cartesian_2d(0.0..1.0, (0.001..30.0).log_scale())
        .map_err(plot_error)?;
    legend
        .configure_mesh()
        .disable_x_axis()
        .disable_mesh()
        .y_desc("relative error (%)")
        .label_style((FONT, 14))
        .axis_desc_style((FONT, 16))
        .draw()
        .map_err(plot_error)?;
    let steps = 120;
    legend
        .draw_series((0..steps).map(|i| {
            let lo = 10f64.powf(-3.0 + (30f64.log10() + 3.0) * i as f64 / steps as f64);
            let hi = 10f64.powf(-3.0 + (30f64.log10() + 3.0) * (i + 1) as f64 / steps as f64);
            Rectangle::new([(0.0, lo), (1.0, hi)], heat_color(lo / 100.0).filled())
        }))
        .map_err(plot_error)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colours_run_from_small_to_large_errors() {
        assert_eq!(heat_color(0.0), RGBColor(68, 1, 84));
        assert_eq!(heat_color(1.0), RGBColor(220, 30, 30));
        let mid = heat_color(0.001);
        assert_ne!(mid, heat_color(0.0));
        assert!((scaled_angle(cos_at(1.5, 200.0), 200.0) - 1.5).abs() < 1e-9);
    }
}
