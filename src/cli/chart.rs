//! The chart of `glint bench --plot`: an SVG drawn by plotters, per scene glint's rays per second
//! in the render phase and, where peers were timed, each program's whole-process time side by
//! side. plotters is built without its font features: the SVG names a generic font family and
//! the viewer draws the text, so no font file is read or needed.

use plotters::coord::ranged1d::SegmentedCoord;
use plotters::coord::types::{RangedCoordf64, RangedCoordusize};
use plotters::prelude::*;

/// One scene's figures for the chart.
#[derive(Clone, Debug)]
pub struct ChartRow {
    pub name: String,
    /// glint's render phase, millions of rays a second.
    pub mrays_per_s: f64,
    /// Whole-process seconds of glint, POV-Ray and Tachyon (`None`: not timed).
    pub whole: Option<[Option<f64>; 3]>,
}

/// The colour of glint's bars (the test finds them by it).
pub const GLINT_COLOUR: RGBColor = RGBColor(0x2b, 0x6c, 0xb0);
/// glint's bars among the peers': lighter, so that the first panel's are the only ones above.
const GLINT_WHOLE: RGBColor = RGBColor(0x8f, 0xb3, 0xde);
const PEER_COLOURS: [RGBColor; 2] = [RGBColor(0xd9, 0x82, 0x2b), RGBColor(0x6a, 0x9f, 0x3a)];
const PROGRAMS: [&str; 3] = ["glint", "POV-Ray", "Tachyon"];

/// The chart as SVG text: `title` above, one bar per scene for glint's Mrays/s, and below it,
/// when any row has whole-process times, a group of bars per scene, one per program timed.
pub fn bench_svg(rows: &[ChartRow], title: &str) -> Result<String, String> {
    let peers = rows.iter().any(|r| r.whole.is_some());
    let height = if peers { 720 } else { 400 };
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (900, height)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let root = root.titled(title, ("sans-serif", 18)).map_err(err)?;
        if peers {
            let (top, bottom) = root.split_vertically(340);
            rays_panel(&top, rows)?;
            whole_panel(&bottom, rows)?;
        } else {
            rays_panel(&root, rows)?;
        }
        root.present().map_err(err)?;
    }
    Ok(svg)
}

fn err(e: impl std::fmt::Display) -> String {
    format!("cannot draw the chart: {e}")
}

/// Category axis labels: the scene names, at the centre of each bar's slot.
fn label(rows: &[ChartRow], v: &SegmentValue<usize>) -> String {
    match v {
        SegmentValue::CenterOf(i) => rows.get(*i).map_or(String::new(), |r| r.name.clone()),
        _ => String::new(),
    }
}

/// The coordinates of one panel: a slot per scene along x, 0 to `top` up y.
type Panel<'a, 'b> =
    ChartContext<'a, SVGBackend<'b>, Cartesian2d<SegmentedCoord<RangedCoordusize>, RangedCoordf64>>;

/// One panel of the chart, captioned, its axes and scene labels drawn.
fn panel<'a, 'b>(
    area: &'a DrawingArea<SVGBackend<'b>, plotters::coord::Shift>,
    rows: &[ChartRow],
    caption: &str,
    unit: &str,
    top: f64,
) -> Result<Panel<'a, 'b>, String> {
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 15))
        .margin(12)
        .x_label_area_size(28)
        .y_label_area_size(52)
        .build_cartesian_2d((0..rows.len().saturating_sub(1)).into_segmented(), 0.0..top)
        .map_err(err)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .light_line_style(TRANSPARENT)
        .x_label_formatter(&|v| label(rows, v))
        .y_desc(unit)
        .draw()
        .map_err(err)?;
    Ok(chart)
}

fn rays_panel(
    area: &DrawingArea<SVGBackend, plotters::coord::Shift>,
    rows: &[ChartRow],
) -> Result<(), String> {
    let top = rows.iter().map(|r| r.mrays_per_s).fold(0.0f64, f64::max).max(1e-3) * 1.15;
    let mut chart = panel(area, rows, "glint, render phase (million rays a second)", "Mrays/s", top)?;
    chart
        .draw_series(rows.iter().enumerate().map(|(i, r)| {
            let (a, b) = (SegmentValue::Exact(i), SegmentValue::Exact(i + 1));
            let mut bar = Rectangle::new([(a, 0.0), (b, r.mrays_per_s)], GLINT_COLOUR.filled());
            bar.set_margin(0, 0, 14, 14);
            bar
        }))
        .map_err(err)?;
    Ok(())
}

fn whole_panel(
    area: &DrawingArea<SVGBackend, plotters::coord::Shift>,
    rows: &[ChartRow],
) -> Result<(), String> {
    let times = |r: &ChartRow| r.whole.unwrap_or([None; 3]);
    let top =
        rows.iter().flat_map(|r| times(r).into_iter().flatten()).fold(0.0f64, f64::max).max(1e-3) * 1.15;
    let mut chart = panel(area, rows, "whole process, seconds (lower is better)", "s", top)?;
    // Each scene's slot in pixels: three bars side by side in it, with a gap at each side.
    let slot = chart.plotting_area().dim_in_pixel().0 as f64 / rows.len().max(1) as f64;
    for (k, program) in PROGRAMS.iter().enumerate() {
        let colour = if k == 0 { GLINT_WHOLE } else { PEER_COLOURS[k - 1] };
        let bars = rows.iter().enumerate().filter_map(|(i, r)| Some((i, times(r)[k]?)));
        chart
            .draw_series(bars.map(|(i, s)| {
                let (a, b) = (SegmentValue::Exact(i), SegmentValue::Exact(i + 1));
                // Three bars side by side in each scene's slot.
                let mut bar = Rectangle::new([(a, 0.0), (b, s)], colour.filled());
                let (left, right) = (0.08 + 0.28 * k as f64, 0.08 + 0.28 * (2 - k) as f64);
                bar.set_margin(0, 0, (slot * left) as u32, (slot * right) as u32);
                bar
            }))
            .map_err(err)?
            .label(*program)
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 12, y + 5)], colour.filled()));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(err)?;
    Ok(())
}
