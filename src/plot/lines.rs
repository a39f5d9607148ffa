//! The shared shape of the figures of lines over linear or logarithmic axes ([`super::axis`]):
//! spectra, noise against speed, mobilities, the trajectory. A [`LineFigure`] is a title and
//! panels side by side ([`Layout::Row`]) or stacked ([`Layout::Column`]); a [`Panel`] is an
//! x axis, a y axis and [`Line`]s, each with a colour, a stroke (solid, dashed, dotted), an
//! optional marker at every point and a legend label (none when empty).
//!
//! Points off an axis (non-finite, not positive on a logarithmic axis, outside the range)
//! are not drawn: a line is split there, never clamped, so a level floor cuts a spectrum
//! cleanly. The legend sits in the corner with fewest points
//! ([`super::style::legend_corner4`]).

use plotters::coord::Shift;
use plotters::prelude::*;

use super::axis::Axis;
use super::canvas::{fail, Draw, DrawResult};
use super::style;

/// How a line is stroked.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stroke {
    Solid,
    /// [`style::DASH`] (flexible wheels, rolling noise of flexible wheels).
    Dashed,
    /// Short dashes (reference curves).
    Dotted,
}

/// A marker drawn at every point of a line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Marker {
    None,
    /// A filled circle of the radius given (px).
    Circle(i32),
    /// A filled square of the half-width given (px).
    Square(i32),
}

/// One line of a panel.
#[derive(Debug, Clone, PartialEq)]
pub struct Line {
    /// Legend text; empty: not in the legend.
    pub label: String,
    pub color: RGBColor,
    pub stroke: Stroke,
    /// Stroke width (px).
    pub width: u32,
    pub marker: Marker,
    /// (x, y) in data units, in drawing order.
    pub points: Vec<(f64, f64)>,
}

impl Line {
    /// A solid line of the series width with no marker.
    pub fn new(label: impl Into<String>, color: RGBColor, points: Vec<(f64, f64)>) -> Self {
        Line {
            label: label.into(),
            color,
            stroke: Stroke::Solid,
            width: style::LINE_PX,
            marker: Marker::None,
            points,
        }
    }

    pub fn stroke(mut self, stroke: Stroke) -> Self {
        self.stroke = stroke;
        self
    }

    pub fn width(mut self, width: u32) -> Self {
        self.width = width;
        self
    }

    pub fn marker(mut self, marker: Marker) -> Self {
        self.marker = marker;
        self
    }
}

/// One chart: axes, caption above it (none when empty), lines in drawing order.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    pub caption: String,
    pub x: Axis,
    pub y: Axis,
    pub lines: Vec<Line>,
}

/// Panels of (caption, lines) that share the axes `x` and `y`.
pub fn panels_on(panels: Vec<(String, Vec<Line>)>, x: &Axis, y: &Axis) -> Vec<Panel> {
    panels
        .into_iter()
        .map(|(caption, lines)| Panel {
            caption,
            x: x.clone(),
            y: y.clone(),
            lines,
        })
        .collect()
}

/// How the panels share the figure.
#[derive(Debug, Clone, PartialEq)]
pub enum Layout {
    /// Side by side, equal widths.
    Row,
    /// Stacked; the relative heights of the panels (as many as panels).
    Column(Vec<u32>),
}

/// A figure of lines, ready to draw.
#[derive(Debug, Clone, PartialEq)]
pub struct LineFigure {
    pub title: String,
    pub size: (u32, u32),
    pub layout: Layout,
    pub panels: Vec<Panel>,
}

/// Runs of consecutive drawable points of `line` (drawing coordinates).
fn segments(line: &Line, x: &Axis, y: &Axis) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut run: Vec<(f64, f64)> = Vec::new();
    for &(a, b) in &line.points {
        if x.contains(a) && y.contains(b) {
            run.push((x.t(a), y.t(b)));
        } else if !run.is_empty() {
            out.push(std::mem::take(&mut run));
        }
    }
    if !run.is_empty() {
        out.push(run);
    }
    out
}

/// Number of drawable points of `line` on the axes.
pub fn drawable_points(line: &Line, x: &Axis, y: &Axis) -> usize {
    segments(line, x, y).iter().map(Vec::len).sum()
}

fn panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &Panel) -> DrawResult {
    let mut builder = ChartBuilder::on(area);
    builder
        .margin(style::MARGIN)
        .x_label_area_size(style::X_LABEL_AREA)
        .y_label_area_size(style::Y_LABEL_AREA_SWEEP);
    if !p.caption.is_empty() {
        builder.caption(&p.caption, style::text(style::CAPTION_PX));
    }
    let mut chart = builder
        .build_cartesian_2d(p.x.coord(), p.y.coord())
        .map_err(fail)?;
    let (xl, yl) = (|u: &f64| p.x.label(*u), |u: &f64| p.y.label(*u));
    chart
        .configure_mesh()
        .bold_line_style(style::GRID)
        .light_line_style(style::LIGHT_GRID)
        .label_style(style::text(style::TICK_PX))
        .x_label_formatter(&xl)
        .y_label_formatter(&yl)
        .axis_desc_style(style::text(style::AXIS_PX))
        .x_desc(p.x.desc.as_str())
        .y_desc(p.y.desc.as_str())
        .draw()
        .map_err(fail)?;
    let mut all = Vec::new();
    for line in &p.lines {
        let color = line.color;
        let stroke = color.stroke_width(line.width);
        let mut labelled = line.label.is_empty();
        for seg in segments(line, &p.x, &p.y) {
            all.extend(seg.iter().copied());
            let anno = match line.stroke {
                Stroke::Solid => chart.draw_series(LineSeries::new(seg.iter().copied(), stroke)),
                Stroke::Dashed => {
                    let (d, g) = style::DASH;
                    chart.draw_series(DashedLineSeries::new(seg.iter().copied(), d, g, stroke))
                }
                Stroke::Dotted => {
                    chart.draw_series(DashedLineSeries::new(seg.iter().copied(), 3, 4, stroke))
                }
            }
            .map_err(fail)?;
            if !labelled {
                labelled = true;
                let (kind, marker) = (line.stroke, line.marker);
                anno.label(line.label.clone()).legend(move |(x, y)| {
                    let gap = match kind {
                        Stroke::Solid => 0,
                        Stroke::Dashed => 5,
                        Stroke::Dotted => 3,
                    };
                    let base = EmptyElement::at((x, y))
                        + PathElement::new([(0, 0), (12 - gap, 0)], stroke)
                        + PathElement::new([(12 + gap, 0), (24, 0)], stroke);
                    // One element type for every marker: the unused shapes are empty.
                    let (rc, rs) = match marker {
                        Marker::None => (0, 0),
                        Marker::Circle(r) => (r, 0),
                        Marker::Square(r) => (0, r),
                    };
                    let fill = |on: bool| {
                        if on {
                            color.filled()
                        } else {
                            TRANSPARENT.filled()
                        }
                    };
                    base + Circle::new((12, 0), rc, fill(rc > 0))
                        + Rectangle::new([(12 - rs, -rs), (12 + rs, rs)], fill(rs > 0))
                });
            }
            match line.marker {
                Marker::None => {}
                Marker::Circle(r) => {
                    chart
                        .draw_series(seg.iter().map(|&q| Circle::new(q, r, color.filled())))
                        .map_err(fail)?;
                }
                Marker::Square(r) => {
                    chart
                        .draw_series(seg.iter().map(|&q| {
                            EmptyElement::at(q) + Rectangle::new([(-r, -r), (r, r)], color.filled())
                        }))
                        .map_err(fail)?;
                }
            }
        }
    }
    if p.lines.iter().any(|l| !l.label.is_empty()) {
        let xr = (p.x.t(p.x.lo), p.x.t(p.x.hi));
        let yr = (p.y.t(p.y.lo), p.y.t(p.y.hi));
        chart
            .configure_series_labels()
            .position(style::legend_corner4(all, xr, yr))
            .label_font(style::text(style::TICK_PX))
            .background_style(style::legend_fill())
            .border_style(style::INK)
            .draw()
            .map_err(fail)?;
    }
    Ok(())
}

impl Draw for LineFigure {
    fn size(&self) -> (u32, u32) {
        self.size
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let body = root
            .titled(&self.title, style::bold(style::TITLE_PX))
            .map_err(fail)?;
        match &self.layout {
            Layout::Row => {
                let areas = body.split_evenly((1, self.panels.len().max(1)));
                for (area, p) in areas.iter().zip(&self.panels) {
                    panel(area, p)?;
                }
            }
            Layout::Column(weights) => {
                let total: u32 = weights.iter().sum::<u32>().max(1);
                let (_, h) = body.dim_in_pixel();
                let mut rest = body;
                for (i, p) in self.panels.iter().enumerate() {
                    let last = i + 1 == self.panels.len();
                    if last {
                        panel(&rest, p)?;
                    } else {
                        let w = weights.get(i).copied().unwrap_or(1);
                        let (top, bottom) = rest.split_vertically(h * w / total);
                        panel(&top, p)?;
                        rest = bottom;
                    }
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_split_where_points_leave_the_axes() {
        let x = Axis::log("f", (10.0, 1000.0));
        let y = Axis::linear("L", (0.0, 10.0), 5);
        let l = Line::new(
            "a",
            style::series_color(0),
            vec![
                (20.0, 1.0),
                (40.0, 2.0),
                (80.0, -5.0), // below the floor
                (160.0, 3.0),
                (f64::NAN, 3.0),
                (0.0, 3.0), // not on a log axis
                (320.0, 4.0),
                (640.0, 5.0),
            ],
        );
        let s = segments(&l, &x, &y);
        assert_eq!(s.len(), 3, "{s:?}");
        assert_eq!(s[0], vec![(20f64.log10(), 1.0), (40f64.log10(), 2.0)]);
        assert_eq!(s[1].len(), 1);
        assert_eq!(s[2].len(), 2);
        assert_eq!(drawable_points(&l, &x, &y), 5);
    }
}
