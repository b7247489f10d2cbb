//! The trade-off as an SVG (plotters): every candidate whose objective is a settling time, at
//! its peak command and settling time, the Pareto front through them, the limit, the spec's
//! gains and the tuned ones.

use super::TuneReport;
use plotters::prelude::*;

const GREY: RGBColor = RGBColor(170, 170, 170);
const FRONT: RGBColor = RGBColor(0, 114, 178);
const BEST: RGBColor = RGBColor(0, 158, 115);
const SPEC: RGBColor = RGBColor(213, 94, 0);
const LIMIT: RGBColor = RGBColor(214, 39, 40);

/// The SVG document of the trade-off.
pub fn trade_off_svg(r: &TuneReport) -> Result<String, String> {
    let err = |e: &dyn std::fmt::Display| e.to_string();
    let points: Vec<(f64, f64)> = r
        .candidates
        .iter()
        .filter(|c| c.settles && c.failed == 0)
        .map(|c| (c.peak_use(), c.objective))
        .collect();
    let extra = [&r.best, &r.spec_gains]
        .into_iter()
        .filter(|c| c.settles)
        .map(|c| (c.peak_use(), c.objective));
    let all: Vec<(f64, f64)> = points.iter().copied().chain(extra).collect();
    let x_hi = all.iter().map(|p| p.0).fold(1.0, f64::max) * 1.08;
    let y_hi = all
        .iter()
        .map(|p| p.1)
        .fold(r.options.t_end * 0.1, f64::max)
        * 1.08;
    let x_label = if r.limits.is_empty() {
        "peak |command|".to_string()
    } else {
        "peak command / its limit (the most used limit)".to_string()
    };
    let y_label = if r.options.quantile >= 1.0 {
        "worst settling time over the box (s)".to_string()
    } else {
        format!("settling time, quantile {} (s)", r.options.quantile)
    };
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (820, 560)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!("{}: speed against peak command", r.system),
                ("sans-serif", 22),
            )
            .margin(14)
            .x_label_area_size(44)
            .y_label_area_size(64)
            .build_cartesian_2d(0.0..x_hi, 0.0..y_hi)
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc(y_label)
            .light_line_style(RGBColor(242, 242, 242))
            .label_style(("sans-serif", 14))
            .axis_desc_style(("sans-serif", 16))
            .draw()
            .map_err(|e| err(&e))?;
        chart
            .draw_series(points.iter().map(|&p| Circle::new(p, 3, GREY.filled())))
            .map_err(|e| err(&e))?
            .label("candidates")
            .legend(|(x, y)| Circle::new((x + 10, y), 3, GREY.filled()));
        let front: Vec<(f64, f64)> = r
            .pareto
            .iter()
            .map(|&i| (r.candidates[i].peak_use(), r.candidates[i].objective))
            .collect();
        chart
            .draw_series(LineSeries::new(
                front.iter().copied(),
                FRONT.stroke_width(2),
            ))
            .map_err(|e| err(&e))?
            .label("Pareto front")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], FRONT.stroke_width(2)));
        chart
            .draw_series(front.iter().map(|&p| Circle::new(p, 4, FRONT.filled())))
            .map_err(|e| err(&e))?;
        if !r.limits.is_empty() {
            chart
                .draw_series(LineSeries::new(
                    [(1.0, 0.0), (1.0, y_hi)],
                    LIMIT.stroke_width(2),
                ))
                .map_err(|e| err(&e))?
                .label("limit")
                .legend(|(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], LIMIT.stroke_width(2))
                });
        }
        for (score, colour, label) in [
            (&r.best, BEST, "tuned gains"),
            (&r.spec_gains, SPEC, "spec's gains"),
        ] {
            if score.settles {
                let p = (score.peak_use(), score.objective);
                chart
                    .draw_series(std::iter::once(TriangleMarker::new(p, 8, colour.filled())))
                    .map_err(|e| err(&e))?
                    .label(label)
                    .legend(move |(x, y)| TriangleMarker::new((x + 10, y), 6, colour.filled()));
            }
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()
            .map_err(|e| err(&e))?;
        root.present().map_err(|e| err(&e))?;
    }
    Ok(svg)
}
