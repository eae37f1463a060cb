//! The plot of `ris tune --plot`: efficiency against M, one line per K,
//! with 95% interval bars, on an axis sized to what is drawn.

use std::ops::Range;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use ris::tune::{Interval, TuneRow};

use crate::error::CliError;
use crate::figure::line_key;

/// What the plot draws of one grid point. The library builds
/// [`TuneRow`]s only inside the tuner, so the plot takes this instead and
/// a test can draw any report, a wild interval included.
#[derive(Debug, Clone, Copy)]
pub(super) struct Point {
    /// M.
    candidates: usize,
    /// K.
    draws: usize,
    /// 1 / (σ² t) with its 95% interval.
    efficiency: Interval,
}

impl From<&TuneRow> for Point {
    fn from(row: &TuneRow) -> Point {
        Point {
            candidates: row.candidates,
            draws: row.draws,
            efficiency: row.efficiency,
        }
    }
}

/// How far above the highest point an interval may raise the y-axis, as a
/// factor: an interval that reaches past it is cut at the top edge.
const INTERVAL_ROOM: f64 = 1.5;
/// Blank space above the top of what is drawn, as a factor.
const HEADROOM: f64 = 1.05;
/// The width of the legend's column right of the chart, in pixels.
const LEGEND_WIDTH: u32 = 250;
/// Half the width of an interval's caps, as a factor on the log M axis.
const CAP: f64 = 1.06;

/// The y-axis: from 0, so that heights compare as ratios, to a little
/// above what is drawn, which is every point and the intervals as far as
/// [`INTERVAL_ROOM`] times the highest point. The points decide, not the
/// intervals' ends, because one interval can be wild (a variance whose
/// interval nearly reaches 0 sends the efficiency's upper end towards
/// infinity) and an axis sized to it would flatten every curve: the top is
/// at most `INTERVAL_ROOM · HEADROOM` (1.575) times the highest point.
/// Values that are not finite are left out; with no positive point the
/// axis is 0 to 1.
fn y_range(points: &[Point]) -> Range<f64> {
    let peak = points
        .iter()
        .map(|p| p.efficiency.value)
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    if peak <= 0.0 {
        return 0.0..1.0;
    }
    // f64::max ignores NaN; an infinite end is cut by the min.
    let reach = points
        .iter()
        .map(|p| p.efficiency.high)
        .fold(peak, f64::max)
        .min(INTERVAL_ROOM * peak);
    0.0..reach * HEADROOM
}

/// An interval as drawn: its ends clipped to the axis, and whether each
/// end is its own (drawn with a cap) or was cut at the axis (drawn
/// without one, so a cut bar does not pass for a short one).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Bar {
    low: f64,
    high: f64,
    low_capped: bool,
    high_capped: bool,
}

/// `interval` clipped to `range`; `None` when it has a NaN end or lies
/// wholly outside.
fn bar(interval: &Interval, range: &Range<f64>) -> Option<Bar> {
    let (low, high) = (interval.low, interval.high);
    if low.is_nan() || high.is_nan() || high < range.start || low > range.end {
        return None;
    }
    Some(Bar {
        low: low.max(range.start),
        high: high.min(range.end),
        low_capped: low >= range.start,
        high_capped: high <= range.end,
    })
}

/// A tick value in scientific notation to three significant digits, as
/// `1.2e6` (`0` for zero): efficiencies run to millions per second, whose
/// digits in full crowd the axis.
fn scientific(value: f64) -> String {
    if value == 0.0 {
        return "0".into();
    }
    // Round away the float noise of tick steps, then print shortest.
    let rounded: f64 = format!("{value:.2e}").parse().unwrap_or(value);
    format!("{rounded:e}")
}

/// The plot's title: the problem and the busy work added to its
/// integrand, which together decide where the curves peak.
pub(super) fn title(name: &str, integrand_cost_ns: f64) -> String {
    format!("Efficiency against M: {name} problem, integrand +{integrand_cost_ns} ns")
}

/// A legend entry's key: a curve's or a level's line, or an interval bar.
#[derive(Debug, Clone, Copy)]
enum Key {
    Line(ShapeStyle),
    Bar,
}

/// The legend in its column right of the chart, where it hides no curve
/// (inside the chart every corner is crossed by some problem's curves).
fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[(String, Key)],
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    const TOP: i32 = 48;
    const ROW: i32 = 20;
    let font =
        TextStyle::from(("sans-serif", 13).into_font()).pos(Pos::new(HPos::Left, VPos::Center));
    let (width, _) = area.dim_in_pixel();
    let bottom = TOP + 8 + ROW * entries.len() as i32;
    area.draw(&Rectangle::new(
        [(0, TOP), (width as i32 - 12, bottom)],
        BLACK,
    ))?;
    for (i, (label, key)) in entries.iter().enumerate() {
        let y = TOP + 4 + ROW * i as i32 + ROW / 2;
        match *key {
            Key::Line(style) => area.draw(&line_key(style)((8, y)))?,
            Key::Bar => area.draw(&PathElement::new(
                [
                    (14, y - 6),
                    (22, y - 6),
                    (18, y - 6),
                    (18, y + 6),
                    (14, y + 6),
                    (22, y + 6),
                ],
                BLACK,
            ))?,
        }
        area.draw(&Text::new(label.as_str(), (36, y), font.clone()))?;
    }
    Ok(())
}

/// The SVG: efficiency against M (log scale), one curve per K with its 95%
/// intervals, and the importance-sampling level; the y-axis by
/// [`y_range`].
pub(super) fn draw(points: &[Point], title: &str) -> Result<String, CliError> {
    let error = |e: &dyn std::fmt::Display| CliError::failed(format!("drawing the plot: {e}"));
    let is = points
        .iter()
        .find(|p| p.candidates == 1 && p.draws == 1)
        .map(|p| p.efficiency.value)
        .filter(|v| v.is_finite());
    let y = y_range(points);
    let max_m = points.iter().map(|p| p.candidates).max().unwrap_or(1) as f64 * 1.5;
    let mut entries = Vec::new();
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1000, 500)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| error(&e))?;
        let (left, right) = root.split_horizontally(1000 - LEGEND_WIDTH);
        let mut chart = ChartBuilder::on(&left)
            .caption(title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d((0.8f64..max_m).log_scale(), y.clone())
            .map_err(|e| error(&e))?;
        chart
            .configure_mesh()
            .x_desc("M (candidates per estimate)")
            .y_desc("efficiency 1/(σ² t)")
            .x_label_formatter(&|m| format!("{m}"))
            .y_label_formatter(&|v| scientific(*v))
            .draw()
            .map_err(|e| error(&e))?;
        let palette = [BLUE, GREEN, MAGENTA, RED, CYAN];
        let mut draws: Vec<usize> = points.iter().map(|p| p.draws).collect();
        draws.sort_unstable();
        draws.dedup();
        for (i, k) in draws.into_iter().enumerate() {
            let colour = palette[i % palette.len()];
            let curve: Vec<&Point> = points
                .iter()
                .filter(|p| p.draws == k && p.efficiency.value.is_finite())
                .collect();
            let line: Vec<(f64, f64)> = curve
                .iter()
                .map(|p| (p.candidates as f64, p.efficiency.value))
                .collect();
            chart
                .draw_series(LineSeries::new(line.clone(), colour.stroke_width(2)))
                .map_err(|e| error(&e))?;
            entries.push((format!("K = {k}"), Key::Line(colour.stroke_width(2))));
            chart
                .draw_series(line.into_iter().map(|p| Circle::new(p, 3, colour.filled())))
                .map_err(|e| error(&e))?;
            let mut segments = Vec::new();
            for p in &curve {
                let Some(b) = bar(&p.efficiency, &y) else {
                    continue;
                };
                let m = p.candidates as f64;
                segments.push([(m, b.low), (m, b.high)]);
                for (end, capped) in [(b.low, b.low_capped), (b.high, b.high_capped)] {
                    if capped {
                        segments.push([(m / CAP, end), (m * CAP, end)]);
                    }
                }
            }
            chart
                .draw_series(
                    segments
                        .into_iter()
                        .map(|s| PathElement::new(s, colour.stroke_width(1))),
                )
                .map_err(|e| error(&e))?;
        }
        entries.push(("95% intervals (no cap: cut off)".into(), Key::Bar));
        if let Some(level) = is {
            chart
                .draw_series(LineSeries::new(
                    [(0.8, level), (max_m, level)],
                    BLACK.stroke_width(1),
                ))
                .map_err(|e| error(&e))?;
            entries.push((
                "importance sampling (M = K = 1)".into(),
                Key::Line(BLACK.into()),
            ));
        }
        draw_legend(&right, &entries).map_err(|e| error(&e))?;
        root.present().map_err(|e| error(&e))?;
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An interval around `value` of ±5%.
    fn near(value: f64) -> Interval {
        Interval {
            value,
            low: 0.95 * value,
            high: 1.05 * value,
        }
    }

    /// A grid like the tuner's, K ∈ {1, 4} and M ∈ {1, 2, …, 512}, with
    /// efficiencies of order 10⁶ and ±5% intervals, except that the row
    /// (M, K) = (8, 1) reaches 10³ times the others' highest end.
    fn wild_grid() -> Vec<Point> {
        let mut points = Vec::new();
        for k in [1, 4] {
            for j in 0..10 {
                let m = 1usize << j;
                let value = 1e6 * (1.0 + (j as f64 - 4.0).abs()).recip() * k as f64;
                points.push(Point {
                    candidates: m,
                    draws: k,
                    efficiency: near(value),
                });
            }
        }
        let highest = points.iter().map(|p| p.efficiency.high).fold(0.0, f64::max);
        points[3].efficiency.high = 1e3 * highest;
        points
    }

    fn peak(points: &[Point]) -> f64 {
        points
            .iter()
            .map(|p| p.efficiency.value)
            .fold(0.0, f64::max)
    }

    /// Every `<text>` of an SVG from plotters: its attributes and its text.
    fn texts(svg: &str) -> Vec<(&str, &str)> {
        svg.split("<text ")
            .skip(1)
            .map(|rest| {
                let (attributes, rest) = rest.split_once('>').expect("a text tag ends");
                let (content, _) = rest.split_once("</text>").expect("a text closes");
                (attributes, content.trim())
            })
            .collect()
    }

    /// The number in attribute `name` of a tag's attributes.
    fn attribute(attributes: &str, name: &str) -> f64 {
        let start = attributes
            .find(&format!(" {name}=\""))
            .or_else(|| attributes.starts_with(&format!("{name}=\"")).then_some(0))
            .unwrap_or_else(|| panic!("no {name} in {attributes}"));
        let value = attributes[start..].split('"').nth(1).unwrap();
        value.parse().unwrap()
    }

    /// The y-axis tick labels of a rendered plot (right-aligned numbers).
    fn y_ticks<'a>(texts: &[(&'a str, &'a str)]) -> Vec<(&'a str, &'a str)> {
        texts
            .iter()
            .filter(|(a, t)| a.contains("text-anchor=\"end\"") && t.parse::<f64>().is_ok())
            .copied()
            .collect()
    }

    /// One wild interval leaves the axis within 2× the highest point and
    /// above every point.
    #[test]
    fn a_wild_interval_does_not_stretch_the_axis() {
        let points = wild_grid();
        let range = y_range(&points);
        let peak = peak(&points);
        assert_eq!(range.start, 0.0);
        assert!(range.end >= peak, "{range:?} below the peak {peak}");
        assert!(range.end <= 2.0 * peak, "{range:?} against the peak {peak}");
    }

    /// Ordinary intervals are drawn whole: the axis reaches every end.
    #[test]
    fn ordinary_intervals_fit_under_the_axis() {
        let mut points = wild_grid();
        points[3].efficiency = near(points[3].efficiency.value);
        let range = y_range(&points);
        for p in &points {
            let b = bar(&p.efficiency, &range).expect("drawn");
            assert!(b.low_capped && b.high_capped, "{p:?} cut by {range:?}");
            assert_eq!((b.low, b.high), (p.efficiency.low, p.efficiency.high));
        }
    }

    /// Infinite, NaN or no values still give a finite axis from 0 with
    /// room above every finite point.
    #[test]
    fn values_that_are_not_finite_leave_a_finite_axis() {
        assert_eq!(y_range(&[]), 0.0..1.0);
        let mut points = wild_grid();
        points[0].efficiency.high = f64::INFINITY;
        points[1].efficiency.high = f64::NAN;
        points[2].efficiency.value = f64::NAN;
        let range = y_range(&points);
        assert!(range.end.is_finite() && range.end >= peak(&wild_grid()));
        assert!(range.end <= 2.0 * peak(&wild_grid()));
    }

    /// A bar is clipped to the axis, loses its cap exactly where it was
    /// cut, and is not drawn with a NaN end or wholly off the axis.
    #[test]
    fn bars_are_clipped_to_the_axis() {
        let range = 0.0..10.0;
        let i = |low, high| Interval {
            value: 5.0,
            low,
            high,
        };
        let drawn = |low, high, low_capped, high_capped| {
            Some(Bar {
                low,
                high,
                low_capped,
                high_capped,
            })
        };
        assert_eq!(bar(&i(4.0, 6.0), &range), drawn(4.0, 6.0, true, true));
        assert_eq!(bar(&i(4.0, 1e9), &range), drawn(4.0, 10.0, true, false));
        assert_eq!(
            bar(&i(-1.0, f64::INFINITY), &range),
            drawn(0.0, 10.0, false, false)
        );
        assert_eq!(bar(&i(f64::NAN, 6.0), &range), None);
        assert_eq!(bar(&i(11.0, 12.0), &range), None);
    }

    /// Ticks read in scientific notation to three digits, without the
    /// float noise of tick steps.
    #[test]
    fn ticks_are_scientific() {
        assert_eq!(scientific(0.0), "0");
        assert_eq!(scientific(1.2e6), "1.2e6");
        assert_eq!(scientific(1_200_000.000_000_000_2), "1.2e6");
        assert_eq!(scientific(0.1 + 0.2), "3e-1");
        assert_eq!(scientific(250_000.0), "2.5e5");
        assert_eq!(scientific(1.234_567e7), "1.23e7");
    }

    /// The rendered plot of a report with one wild interval: its largest
    /// y tick is within 2× the highest point, every tick is in scientific
    /// notation, the title names the problem and the integrand's cost,
    /// and importance sampling's level is in the legend.
    #[test]
    fn the_rendered_axis_follows_the_points() {
        let points = wild_grid();
        let svg = draw(&points, &title("book", 1000.0)).unwrap();
        let texts = texts(&svg);
        let ticks = y_ticks(&texts);
        assert!(ticks.len() >= 3, "{ticks:?}");
        let top = ticks
            .iter()
            .map(|(_, t)| t.parse::<f64>().unwrap())
            .fold(0.0, f64::max);
        let peak = peak(&points);
        assert!(
            top <= 2.0 * peak,
            "largest tick {top}, highest point {peak}"
        );
        assert!(
            top >= 0.5 * peak,
            "largest tick {top}, highest point {peak}"
        );
        for (_, t) in &ticks {
            assert!(*t == "0" || t.contains('e'), "tick {t} is not scientific");
        }
        let content = |s: &str| texts.iter().any(|(_, t)| t.contains(s));
        assert!(content("book problem, integrand +1000 ns"), "{texts:?}");
        assert!(content("importance sampling (M = K = 1)"), "{texts:?}");
    }

    /// The rotated y-axis label ends left of where the widest tick label
    /// begins (each character taken as 0.65 em, wider than a sans-serif
    /// digit), so the two do not overlap.
    #[test]
    fn the_axis_label_clears_the_ticks() {
        let points = wild_grid();
        let svg = draw(&points, &title("book", 1000.0)).unwrap();
        let texts = texts(&svg);
        let (label, _) = texts
            .iter()
            .find(|(a, t)| a.contains("rotate(") && t.starts_with("efficiency"))
            .expect("a rotated y-axis label");
        // Turned a quarter, the label's glyphs span one em to the right of x.
        let label_right = attribute(label, "x") + attribute(label, "font-size");
        let ticks_left = y_ticks(&texts)
            .iter()
            .map(|(a, t)| {
                attribute(a, "x") - 0.65 * attribute(a, "font-size") * t.chars().count() as f64
            })
            .fold(f64::INFINITY, f64::min);
        assert!(
            label_right + 2.0 <= ticks_left,
            "label ends at {label_right}, ticks begin at {ticks_left}"
        );
    }
}
