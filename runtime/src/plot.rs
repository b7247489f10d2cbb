//! SVG plots of a trajectory, drawn with plotters.
//!
//! - [`time_response`]: the paper's figure, "time response of states and magnitude of the
//!   control force": configuration and velocities against time in the upper panel (an SO3
//!   factor `Q` as its rotation vector `log Q`), `|γ|` in the lower one;
//! - [`path`]: the path of the point `(x, y)` in the plane, for mobile robots (layouts with
//!   scalar factors named `x` and `y`, or an `SE2`/`SE3` factor's position);
//! - [`residuals`]: `|A v|`, `|A z|` and `|QᵀQ − I|` on a logarithmic scale;
//! - [`tracking`]: a tracking run's `V(E)` and `|E − e|` per factor on a logarithmic scale (the
//!   path plot then draws the reference's path too).
//!
//! Each returns the SVG document as a `String`; [`write_all`] saves them next to each other.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::trajectory::Trajectory;

/// A plot could not be drawn or saved.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The plotting library failed.
    #[error("drawing failed: {0}")]
    Draw(String),
    /// The plot needs a series the trajectory does not have (e.g. `W` without constants).
    #[error("the trajectory has no {0}")]
    Missing(&'static str),
    /// The file could not be written.
    #[error("writing {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
}

fn draw_err<E: std::fmt::Display>(e: E) -> PlotError {
    PlotError::Draw(e.to_string())
}

/// Distinct colours (Okabe–Ito, then Tableau), legible on white.
const COLOURS: [RGBColor; 12] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 0, 0),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(188, 189, 34),
    RGBColor(127, 127, 127),
    RGBColor(214, 39, 40),
];

/// Tick labels without `-0` and without float noise (`0.30000000000000004`).
fn tick(v: &f64) -> String {
    let scale = 10f64
        .powi(6 - v.abs().max(1e-300).log10().ceil() as i32)
        .min(1e12);
    let r = (v * scale).round() / scale;
    if r == 0.0 { "0".into() } else { format!("{r}") }
}

const GRID: RGBColor = RGBColor(242, 242, 242);

fn colour(i: usize) -> RGBColor {
    COLOURS[i % COLOURS.len()]
}

type Series = (String, Vec<(f64, f64)>);

/// The named time series of the upper panel: scalar coordinates, rotation vectors, velocities.
fn state_series(traj: &Trajectory) -> Vec<Series> {
    let layout = &traj.layout;
    let mut out: Vec<Series> = Vec::new();
    for (c, _, f) in layout.offsets() {
        let ops = f.kind.ops();
        let per_sample: Vec<_> = traj
            .samples
            .iter()
            .map(|s| {
                (
                    s.t,
                    ops.plot_series(&f.name, &s.state.q[c..c + ops.config_len()]),
                )
            })
            .collect();
        let Some((_, first)) = per_sample.first() else {
            continue;
        };
        for (k, (name, _)) in first.iter().enumerate() {
            out.push((
                name.clone(),
                per_sample.iter().map(|(t, vals)| (*t, vals[k].1)).collect(),
            ));
        }
    }
    for (a, name) in layout.frame_names().into_iter().enumerate() {
        out.push((
            name.to_string(),
            traj.samples.iter().map(|s| (s.t, s.state.v[a])).collect(),
        ));
    }
    out
}

/// `(min, max)` of the values, widened by 5% (and to a unit interval when flat).
fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
        (a.min(x), b.max(x))
    });
    if !lo.is_finite() || !hi.is_finite() {
        return (0.0, 1.0);
    }
    let pad = if hi > lo {
        0.05 * (hi - lo)
    } else {
        0.5 * lo.abs().max(1.0)
    };
    (lo - pad, hi + pad)
}

fn t_range(traj: &Trajectory) -> (f64, f64) {
    let t0 = traj.samples.first().map_or(0.0, |s| s.t);
    let t1 = traj.samples.last().map_or(1.0, |s| s.t);
    if t1 > t0 { (t0, t1) } else { (t0, t0 + 1.0) }
}

/// Draw line series with a legend into `area`.
fn lines(
    area: &DrawingArea<SVGBackend<'_>, Shift>,
    caption: &str,
    y_label: &str,
    t: (f64, f64),
    series: &[Series],
) -> Result<(), PlotError> {
    let y = range(series.iter().flat_map(|(_, s)| s.iter().map(|p| p.1)));
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 20))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(t.0..t.1, y.0..y.1)
        .map_err(draw_err)?;
    chart
        .configure_mesh()
        .x_desc("time t")
        .y_desc(y_label)
        .light_line_style(GRID)
        .max_light_lines(1)
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 16))
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .draw()
        .map_err(draw_err)?;
    for (i, (name, pts)) in series.iter().enumerate() {
        let c = colour(i);
        chart
            .draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(2)))
            .map_err(draw_err)?
            .label(name.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()
        .map_err(draw_err)?;
    Ok(())
}

/// The paper's figure: states (configuration and velocities) and `|γ|` against time, and a third
/// panel with the actuator commands `u` when the run has them (`input` items).
///
/// ```
/// use nhpid_runtime::{plot, simulate, SimOptions, State, System, reference::HandUnicycle};
/// let sys = HandUnicycle::default();
/// let l = sys.layout();
/// let x0 = State::zeros(l).with_scalar(l, "x", 1.0).unwrap();
/// let traj = simulate(&sys, &x0, &SimOptions::new(2.0).with_samples(21)).unwrap();
/// let svg = plot::time_response(&traj).unwrap();
/// assert!(svg.contains("Time response of states"));
/// ```
pub fn time_response(traj: &Trajectory) -> Result<String, PlotError> {
    let mut svg = String::new();
    {
        let k = traj.samples.first().map_or(0, |s| s.inputs.len());
        let height = if k > 0 { 1080 } else { 800 };
        let root = SVGBackend::with_string(&mut svg, (900, height)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        let root = root
            .titled(
                &format!(
                    "Time response of states and magnitude of the control force ({})",
                    traj.system
                ),
                ("sans-serif", 24),
            )
            .map_err(draw_err)?;
        let (upper, lower) = root.split_vertically(480);
        let t = t_range(traj);
        lines(
            &upper,
            "States: configuration and velocities",
            "state",
            t,
            &state_series(traj),
        )?;
        let (lower, inputs) = if k > 0 {
            let (a, b) = lower.split_vertically(280);
            (a, Some(b))
        } else {
            (lower, None)
        };
        let gamma = traj.samples.iter().map(|s| (s.t, s.control_norm)).collect();
        lines(
            &lower,
            "Magnitude of the control force",
            "|γ|",
            t,
            &[("|γ|".into(), gamma)],
        )?;
        if let Some(area) = inputs {
            let series: Vec<Series> = (0..k)
                .map(|i| {
                    let pts = traj
                        .samples
                        .iter()
                        .map(|s| (s.t, s.inputs.get(i).copied().unwrap_or(f64::NAN)))
                        .collect();
                    (format!("u[{i}]"), pts)
                })
                .collect();
            lines(&area, "Actuator commands", "u", t, &series)?;
        }
        root.present().map_err(draw_err)?;
    }
    Ok(svg)
}

/// The path `(x(t), y(t))` in the plane, with start and end marked. Needs scalar factors named
/// `x` and `y`, or a factor with a position in the plane (`SE2`, `SE3`).
pub fn path(traj: &Trajectory) -> Result<String, PlotError> {
    let plane = plane_of(traj)?;
    let pts: Vec<(f64, f64)> = traj.samples.iter().map(|s| plane(&s.state.q)).collect();
    // a tracking run's reference path, dashed
    let reference: Vec<(f64, f64)> = traj
        .samples
        .iter()
        .filter_map(|s| s.reference.as_deref().map(&plane))
        .collect();
    let all = || pts.iter().chain(&reference);
    let (mut x0, mut x1) = range(all().map(|p| p.0));
    let (mut y0, mut y1) = range(all().map(|p| p.1));
    // Equal scales on both axes: widen the narrower range.
    let (w, h) = (x1 - x0, y1 - y0);
    if w > h {
        let c = 0.5 * (y0 + y1);
        (y0, y1) = (c - 0.5 * w, c + 0.5 * w);
    } else {
        let c = 0.5 * (x0 + x1);
        (x0, x1) = (c - 0.5 * h, c + 0.5 * h);
    }
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (720, 720)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!("Path in the plane ({})", traj.system),
                ("sans-serif", 24),
            )
            .margin(15)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(draw_err)?;
        chart
            .configure_mesh()
            .x_desc("x")
            .y_desc("y")
            .light_line_style(GRID)
            .max_light_lines(1)
            .label_style(("sans-serif", 14))
            .axis_desc_style(("sans-serif", 16))
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
            .draw()
            .map_err(draw_err)?;
        let c = colour(0);
        chart
            .draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(2)))
            .map_err(draw_err)?
            .label("path")
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
        if !reference.is_empty() {
            let cr = colour(3);
            chart
                .draw_series(DashedLineSeries::new(
                    reference.iter().copied(),
                    6,
                    4,
                    cr.stroke_width(2),
                ))
                .map_err(draw_err)?
                .label("reference")
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], cr.stroke_width(2))
                });
        }
        let (start, end) = (pts[0], pts[pts.len() - 1]);
        let cs = colour(2);
        chart
            .draw_series(std::iter::once(Circle::new(start, 6, cs.filled())))
            .map_err(draw_err)?
            .label("start")
            .legend(move |(x, y)| Circle::new((x + 10, y), 5, cs.filled()));
        let ce = colour(1);
        chart
            .draw_series(std::iter::once(Cross::new(end, 7, ce.stroke_width(3))))
            .map_err(draw_err)?
            .label("end")
            .legend(move |(x, y)| Cross::new((x + 10, y), 5, ce.stroke_width(2)));
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()
            .map_err(draw_err)?;
        root.present().map_err(draw_err)?;
    }
    Ok(svg)
}

/// The plane position `(x, y)` of a configuration: scalar factors named `x` and `y`, or the
/// first factor with a position in the plane (`SE2`, `SE3`).
fn plane_of(traj: &Trajectory) -> Result<impl Fn(&[f64]) -> (f64, f64) + '_, PlotError> {
    let scalar = |name: &str| {
        traj.layout
            .offsets()
            .find(|(_, _, f)| f.name == name && f.kind.config_len() == 1)
            .map(|(c, _, _)| c)
    };
    let first = traj.samples.first().ok_or(PlotError::Missing("samples"))?;
    enum Plane {
        Scalars(usize, usize),
        Group(usize, &'static dyn crate::factor::KindOps),
    }
    let plane = match (scalar("x"), scalar("y")) {
        (Some(x), Some(y)) => Plane::Scalars(x, y),
        _ => {
            let found = traj.layout.offsets().find(|(c, _, f)| {
                let q = &first.state.q[*c..*c + f.kind.config_len()];
                f.kind.ops().plane_position(q).is_some()
            });
            let (c, _, f) = found.ok_or(PlotError::Missing(
                "scalar factors `x`, `y` or a rigid motion",
            ))?;
            Plane::Group(c, f.kind.ops())
        }
    };
    Ok(move |q: &[f64]| match plane {
        Plane::Scalars(x, y) => (q[x], q[y]),
        Plane::Group(c, ops) => ops
            .plane_position(&q[c..c + ops.config_len()])
            .unwrap_or((f64::NAN, f64::NAN)),
    })
}

/// Residuals below this count as zero: they are drawn on the bottom of the logarithmic axis.
const LOG_FLOOR: f64 = 1e-300;

/// The constraint residual `|A v|`, integral residual `|A z|` and, with rotations, the
/// orthogonality error `|QᵀQ − I|`, on a logarithmic scale.
pub fn residuals(traj: &Trajectory) -> Result<String, PlotError> {
    let get = |f: fn(&crate::trajectory::Sample) -> f64| -> Vec<(f64, f64)> {
        traj.samples.iter().map(|s| (s.t, f(s))).collect()
    };
    let mut series: Vec<Series> = vec![
        ("|A v|  (constraint)".into(), get(|s| s.constraint_residual)),
        (
            "|A z|  (integral error)".into(),
            get(|s| s.integral_residual),
        ),
    ];
    if traj
        .layout
        .factors()
        .iter()
        .any(|f| f.kind.ops().can_leave_group())
    {
        series.push((
            "|QᵀQ − I|  (orthogonality)".into(),
            get(|s| s.orthogonality_error),
        ));
    }
    log_chart(
        traj,
        &format!("Constraint and group residuals ({})", traj.system),
        "residual (log scale)",
        series,
    )
}

/// The tracking error of a run with a reference: `V(E)` and `|E − e|` per factor against time,
/// on a logarithmic scale (exponential convergence is a straight line, a bounded error levels
/// off).
pub fn tracking(traj: &Trajectory) -> Result<String, PlotError> {
    let first = traj.samples.first().ok_or(PlotError::Missing("samples"))?;
    if first.reference.is_none() {
        return Err(PlotError::Missing("reference (it regulates)"));
    }
    let mut series: Vec<Series> = vec![(
        "V(E)".into(),
        traj.samples.iter().map(|s| (s.t, s.morse)).collect(),
    )];
    for (k, (name, _)) in first.tracking_error.iter().enumerate() {
        series.push((
            format!("|E − e|  {name}"),
            traj.samples
                .iter()
                .map(|s| (s.t, s.tracking_error[k].1))
                .collect(),
        ));
    }
    log_chart(
        traj,
        &format!("Tracking error ({})", traj.system),
        "error (log scale)",
        series,
    )
}

/// Time series on a logarithmic axis.
fn log_chart(
    traj: &Trajectory,
    title: &str,
    y_desc: &str,
    mut series: Vec<Series>,
) -> Result<String, PlotError> {
    // The axis spans the positive values; zeros (exact at t = 0, say) sit on its bottom edge.
    let positive: Vec<f64> = series
        .iter()
        .flat_map(|(_, s)| s.iter().map(|p| p.1))
        .filter(|&r| r > LOG_FLOOR)
        .collect();
    let hi = positive.iter().copied().fold(1e-16, f64::max);
    let lo = positive.iter().copied().fold(hi, f64::min);
    let (lo, hi) = (lo / 3.0, (hi * 10.0).max(lo * 100.0));
    for (_, pts) in &mut series {
        for p in pts.iter_mut() {
            p.1 = p.1.max(lo);
        }
    }
    let t = t_range(traj);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (900, 500)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 24))
            .margin(15)
            .x_label_area_size(40)
            .y_label_area_size(80)
            .build_cartesian_2d(t.0..t.1, (lo..hi).log_scale())
            .map_err(draw_err)?;
        chart
            .configure_mesh()
            .x_desc("time t")
            .y_desc(y_desc)
            .y_label_formatter(&|y| format!("{y:.0e}"))
            .light_line_style(GRID)
            .max_light_lines(1)
            .label_style(("sans-serif", 14))
            .axis_desc_style(("sans-serif", 16))
            .x_label_formatter(&tick)
            .draw()
            .map_err(draw_err)?;
        for (i, (name, pts)) in series.iter().enumerate() {
            let c = colour(i);
            chart
                .draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(2)))
                .map_err(draw_err)?
                .label(name.as_str())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()
            .map_err(draw_err)?;
        root.present().map_err(draw_err)?;
    }
    Ok(svg)
}

/// Write `<stem>_response.svg`, `<stem>_residuals.svg` and, for mobile robots,
/// `<stem>_path.svg` into `dir`; returns the paths written.
pub fn write_all(traj: &Trajectory, dir: &Path, stem: &str) -> Result<Vec<PathBuf>, PlotError> {
    let mut plots = vec![
        ("response", time_response(traj)?),
        ("residuals", residuals(traj)?),
    ];
    if plane_of(traj).is_ok() {
        plots.push(("path", path(traj)?));
    }
    if traj.samples.first().is_some_and(|s| s.reference.is_some()) {
        plots.push(("tracking", tracking(traj)?));
    }
    plots
        .into_iter()
        .map(|(kind, svg)| {
            let path = dir.join(format!("{stem}_{kind}.svg"));
            std::fs::write(&path, svg).map_err(|source| PlotError::Io {
                path: path.clone(),
                source,
            })?;
            Ok(path)
        })
        .collect()
}
