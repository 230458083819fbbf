//! SVG figures for `--plot FILE.svg`.
//!
//! This module knows nothing about eaplan's subcommands: a caller builds a
//! [`Figure`] of one or more [`Panel`]s (one line per [`Series`], optional
//! [`Marker`]s for an optimum and vertical lines for a crossover speed) and
//! hands it to [`render_svg`]; [`write_atomic`] writes the string to a file
//! whole or not at all.
//!
//! Rendering uses `plotters`' SVG backend without any font feature: text is
//! emitted as SVG `<text>` elements (font family `sans-serif`) that the viewer
//! lays out, so no font file is needed at run time. Label boxes (legend width,
//! axis label areas) are sized from plotters' built-in estimate of text width.
//!
//! Data rules: every panel needs at least one series, every series at least
//! one point, and every coordinate (points, markers, vertical lines) must be
//! finite. Violations are reported as a [`PlotError`]; nothing is silently
//! skipped, so a caller that wants to leave out e.g. infeasible speeds filters
//! them before building the series.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::Cartesian2d;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// Font family of every text element; resolved by the SVG viewer.
const FONT: &str = "sans-serif";
/// Pixel size of one panel laid out alone.
const SINGLE: (u32, u32) = (960, 640);
/// Pixel size of each panel in a multi-panel figure.
const PANEL: (u32, u32) = (880, 600);
/// Target number of tick labels per axis.
const X_TICKS: usize = 10;
const Y_TICKS: usize = 8;

/// Colours of the Okabe–Ito colour-blind-safe palette (black last, used for markers too).
pub const PALETTE_LEN: usize = 7;
/// The colours of the series, in order.
const PALETTE: [RGBColor; PALETTE_LEN] = [
    RGBColor(0, 114, 178),   // blue
    RGBColor(213, 94, 0),    // vermillion
    RGBColor(0, 158, 115),   // bluish green
    RGBColor(204, 121, 167), // reddish purple
    RGBColor(230, 159, 0),   // orange
    RGBColor(86, 180, 233),  // sky blue
    RGBColor(0, 0, 0),       // black
];

/// One line of a panel, e.g. one fade scenario.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Series {
    /// Name shown in the legend (e.g. the scenario name `sqrt`).
    pub name: String,
    /// `(x, y)` points in drawing order; at least one, all finite.
    pub points: Vec<(f64, f64)>,
    /// Palette colour index; `None`: the series' position in the panel. Several series may
    /// share one (a group's median and its P10/P90 lines).
    pub colour: Option<usize>,
    /// Drawn dashed, thinner (a secondary line: a band's edge, a threshold).
    pub dashed: bool,
    /// Left out of the legend (a series whose entry another one's name covers).
    pub unlabelled: bool,
}

impl Series {
    /// A series named `name` through `points`.
    pub fn new(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            name: name.into(),
            points,
            ..Self::default()
        }
    }

    /// This series in palette colour `i`.
    pub fn colour(mut self, i: usize) -> Self {
        self.colour = Some(i);
        self
    }

    /// This series dashed and thinner.
    pub fn dashed(mut self) -> Self {
        self.dashed = true;
        self
    }

    /// This series without a legend entry.
    pub fn unlabelled(mut self) -> Self {
        self.unlabelled = true;
        self
    }
}

/// A labelled point, e.g. an optimum or a crossover.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Marker {
    /// X coordinate in data units.
    pub x: f64,
    /// Y coordinate in data units.
    pub y: f64,
    /// Text drawn next to the point (e.g. `optimum 99.8 km/h`).
    pub label: String,
}

impl Marker {
    /// A marker at `(x, y)` labelled `label`.
    pub fn new(x: f64, y: f64, label: impl Into<String>) -> Self {
        Self {
            x,
            y,
            label: label.into(),
        }
    }
}

/// Where a panel's legend goes.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum LegendPos {
    /// The plot corner that the data cover least.
    #[default]
    Auto,
    /// Top left corner of the plot area.
    UpperLeft,
    /// Top right corner of the plot area.
    UpperRight,
    /// Bottom left corner of the plot area.
    LowerLeft,
    /// Bottom right corner of the plot area.
    LowerRight,
}

/// One set of axes: title, axis labels, lines, markers and vertical lines.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Panel {
    /// Caption above the plot (e.g. `(a) Flights vs cruise speed`).
    pub title: String,
    /// X axis quantity with unit, e.g. `cruise speed (km/h)`.
    pub x_label: String,
    /// Y axis quantity with unit, e.g. `total endurance (h)`.
    pub y_label: String,
    /// The lines, one per scenario; at least one.
    pub series: Vec<Series>,
    /// Labelled points drawn on top of the lines.
    pub markers: Vec<Marker>,
    /// Dashed vertical lines at `x` with a label, e.g. a crossover speed.
    pub vlines: Vec<(f64, String)>,
    /// Legend placement; [`LegendPos::Auto`] by default.
    pub legend: LegendPos,
    /// Room above the data for the legend: the y axis is extended by this fraction of the
    /// data's range (0: none), so that a legend in an upper corner covers no line.
    pub legend_headroom: f64,
}

impl Panel {
    /// An empty panel with a title and axis labels; push series, markers
    /// and vertical lines into its fields.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            ..Self::default()
        }
    }
}

/// How the panels of a multi-panel figure are arranged.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Layout {
    /// Panels in one row, left to right.
    #[default]
    SideBySide,
    /// Panels in one column, top to bottom.
    Stacked,
}

/// A whole figure: one panel, or several (e.g. Fig. 6a + 6b).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Figure {
    /// The panels, at least one.
    pub panels: Vec<Panel>,
    /// Arrangement when there is more than one panel.
    pub layout: Layout,
}

impl Figure {
    /// A figure of one panel.
    pub fn single(panel: Panel) -> Self {
        Self {
            panels: vec![panel],
            layout: Layout::default(),
        }
    }
}

/// Why a figure could not be rendered or written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The figure has no panel.
    #[error("plot has no panels")]
    NoPanels,
    /// A panel has no series.
    #[error("plot panel '{panel}' has no data series")]
    NoSeries {
        /// Title of the panel.
        panel: String,
    },
    /// A series has no point.
    #[error("plot panel '{panel}': series '{series}' has no points")]
    EmptySeries {
        /// Title of the panel.
        panel: String,
        /// Name of the series.
        series: String,
    },
    /// A coordinate is NaN or infinite.
    #[error("plot panel '{panel}': {what} has a non-finite value ({x}, {y})")]
    NonFinite {
        /// Title of the panel.
        panel: String,
        /// Which element, e.g. `point 3 of series 'sqrt'`.
        what: String,
        /// The x value.
        x: f64,
        /// The y value.
        y: f64,
    },
    /// plotters failed while drawing.
    #[error("plot rendering failed: {0}")]
    Render(String),
    /// The SVG could not be written to the file.
    #[error("cannot write plot to '{}': {source}", path.display())]
    Write {
        /// The file that could not be written.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
}

/// Writes `bytes` to `path` so that `path` is either its old self or the complete new file,
/// never a partial one: the bytes go to a new hidden temporary file in the same directory
/// (`.NAME.PID.N.tmp`), are flushed to disk, and the file is renamed over `path`. On any failure
/// the temporary file is removed and `path` is left as it was. A symbolic link at `path` is
/// replaced by the file, not written through.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), PlotError> {
    ea_report::write_atomic(path, bytes).map_err(|source| PlotError::Write {
        path: path.to_path_buf(),
        source,
    })
}

/// Render `fig` to an SVG document in a string.
pub fn render_svg(fig: &Figure) -> Result<String, PlotError> {
    validate(fig)?;
    let n = fig.panels.len() as u32;
    let size = match (n, fig.layout) {
        (1, _) => SINGLE,
        (_, Layout::SideBySide) => (PANEL.0 * n, PANEL.1),
        (_, Layout::Stacked) => (PANEL.0, PANEL.1 * n),
    };
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE).map_err(render_err)?;
        let areas = match fig.layout {
            Layout::SideBySide => root.split_evenly((1, n as usize)),
            Layout::Stacked => root.split_evenly((n as usize, 1)),
        };
        for (panel, area) in fig.panels.iter().zip(&areas) {
            draw_panel(panel, area)?;
        }
        root.present().map_err(render_err)?;
    }
    Ok(svg)
}

fn render_err(e: impl std::fmt::Display) -> PlotError {
    PlotError::Render(e.to_string())
}

fn validate(fig: &Figure) -> Result<(), PlotError> {
    if fig.panels.is_empty() {
        return Err(PlotError::NoPanels);
    }
    for p in &fig.panels {
        let non_finite = |what: String, x: f64, y: f64| PlotError::NonFinite {
            panel: p.title.clone(),
            what,
            x,
            y,
        };
        if p.series.is_empty() {
            return Err(PlotError::NoSeries {
                panel: p.title.clone(),
            });
        }
        for s in &p.series {
            if s.points.is_empty() {
                return Err(PlotError::EmptySeries {
                    panel: p.title.clone(),
                    series: s.name.clone(),
                });
            }
            if let Some((i, &(x, y))) = s
                .points
                .iter()
                .enumerate()
                .find(|(_, (x, y))| !x.is_finite() || !y.is_finite())
            {
                return Err(non_finite(
                    format!("point {i} of series '{}'", s.name),
                    x,
                    y,
                ));
            }
        }
        for m in &p.markers {
            if !m.x.is_finite() || !m.y.is_finite() {
                return Err(non_finite(format!("marker '{}'", m.label), m.x, m.y));
            }
        }
        for (x, label) in &p.vlines {
            if !x.is_finite() {
                return Err(non_finite(format!("vertical line '{label}'"), *x, 0.0));
            }
        }
    }
    Ok(())
}

/// One axis: its bounds, tick positions and how ticks are printed.
#[derive(Debug, Clone, PartialEq)]
struct Axis {
    lo: f64,
    hi: f64,
    ticks: Vec<f64>,
    decimals: usize,
    group_thousands: bool,
}

impl Axis {
    /// Axis over the data extent `[lo, hi]`. With `round_out`, the extent is
    /// padded by 4 % and widened to whole tick steps (a y axis whose end ticks
    /// carry labels); without, it is the data extent exactly (an x axis that
    /// starts and ends with the sweep). Padding never crosses zero.
    fn new(lo: f64, hi: f64, round_out: bool, max_ticks: usize) -> Self {
        let (mut lo, mut hi) = (lo, hi);
        if hi - lo <= f64::EPSILON * hi.abs().max(1.0) {
            let d = if lo == 0.0 { 1.0 } else { lo.abs() * 0.1 };
            let (l, h) = (lo - d, hi + d);
            (lo, hi) = if lo >= 0.0 && l < 0.0 {
                (0.0, h)
            } else {
                (l, h)
            };
        }
        // A count axis starting at flight or cycle 1 reads better from 0.
        if lo > 0.0 && lo <= 0.02 * (hi - lo) {
            lo = 0.0;
        }
        if round_out {
            let pad = 0.04 * (hi - lo);
            lo = if lo >= 0.0 {
                (lo - pad).max(0.0)
            } else {
                lo - pad
            };
            hi = if hi <= 0.0 {
                (hi + pad).min(0.0)
            } else {
                hi + pad
            };
            let step = nice_step((hi - lo) / max_ticks as f64);
            lo = (lo / step + 1e-9).floor() * step;
            hi = (hi / step - 1e-9).ceil() * step;
        }
        // The ticks are plotters' own, so the labels below match what it draws.
        let ticks = RangedCoordf64::from(lo..hi).key_points(max_ticks + 1);
        let step = match ticks.as_slice() {
            [a, b, ..] => b - a,
            _ => hi - lo,
        };
        let decimals = (-(step.log10() + 1e-9).floor()).clamp(0.0, 12.0) as usize;
        let group_thousands = lo.abs().max(hi.abs()) >= 1e4;
        Self {
            lo,
            hi,
            ticks,
            decimals,
            group_thousands,
        }
    }

    fn format(&self, v: f64) -> String {
        format_tick(v, self.decimals, self.group_thousands)
    }
}

/// Smallest 1, 2 or 5 × 10^k that is at least `raw`.
fn nice_step(raw: f64) -> f64 {
    let mag = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw * (1.0 - 1e-9))
        .unwrap_or(10.0 * mag)
}

/// A tick label with fixed decimals, optionally with thousands grouped by
/// commas (`985,000`).
fn format_tick(v: f64, decimals: usize, group: bool) -> String {
    let s = format!("{v:.decimals$}");
    let (sign, s) = match s.strip_prefix('-') {
        Some(rest) if rest.bytes().any(|c| c.is_ascii_digit() && c != b'0') => ("-", rest),
        Some(rest) => ("", rest),
        None => ("", s.as_str()),
    };
    let (int, frac) = s.split_once('.').unwrap_or((s, ""));
    let mut out = String::from(sign);
    for (i, c) in int.chars().enumerate() {
        if group && i > 0 && (int.len() - i) % 3 == 0 {
            out.push(',');
        }
        out.push(c);
    }
    if !frac.is_empty() {
        out.push('.');
        out.push_str(frac);
    }
    out
}

/// plotters' own estimate of a text's pixel width (its font-less estimate:
/// 0.7 em per character; real sans-serif fonts are a little narrower).
fn text_width(text: &str, size: f64) -> f64 {
    size / 1.24 / 1.24 * 0.7 * text.chars().count() as f64
}

const TITLE_SIZE: f64 = 30.0;
const DESC_SIZE: f64 = 26.0;
const TICK_SIZE: f64 = 22.0;
const LEGEND_SIZE: f64 = 22.0;
const MARKER_SIZE: f64 = 21.0;
const LEGEND_MARGIN: u32 = 14;
const LEGEND_LINE: u32 = 44;

/// A pixel rectangle `[x0, x1) × [y0, y1)`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Rect {
    x0: f64,
    y0: f64,
    x1: f64,
    y1: f64,
}

impl Rect {
    fn overlaps(&self, o: &Rect) -> bool {
        self.x0 < o.x1 && o.x0 < self.x1 && self.y0 < o.y1 && o.y0 < self.y1
    }
    fn contains(&self, (x, y): (f64, f64)) -> bool {
        x >= self.x0 && x < self.x1 && y >= self.y0 && y < self.y1
    }
    fn inside(&self, o: &Rect) -> bool {
        self.x0 >= o.x0 && self.x1 <= o.x1 && self.y0 >= o.y0 && self.y1 <= o.y1
    }
}

/// The chart of one panel: plotters' context on f64 data coordinates.
type Chart<'a, 'b> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Draws one panel: axes and grid, vertical lines, the series, marker labels placed clear of
/// the legend and of each other, then the legend.
fn draw_panel(p: &Panel, area: &DrawingArea<SVGBackend, Shift>) -> Result<(), PlotError> {
    let (x_axis, y_axis) = panel_axes(p);
    let mut chart = draw_axes(p, area, &x_axis, &y_axis)?;
    let geometry = Geometry::of(p, &chart);
    draw_vlines(p, &mut chart, &x_axis, &y_axis)?;
    draw_series(p, &mut chart)?;
    let (position, legend_rect) = legend_place(p, &geometry);
    draw_markers(p, &mut chart, &geometry, &legend_rect)?;
    draw_legend(&mut chart, position)
}

/// The x axis over the data (points, markers, vertical lines) exactly, the y axis over points
/// and markers, padded and rounded out to whole ticks.
fn panel_axes(p: &Panel) -> (Axis, Axis) {
    let pts = || p.series.iter().flat_map(|s| s.points.iter().copied());
    let extent = |it: &mut dyn Iterator<Item = f64>| {
        it.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        })
    };
    let (x_lo, x_hi) = extent(
        &mut pts()
            .map(|(x, _)| x)
            .chain(p.markers.iter().map(|m| m.x))
            .chain(p.vlines.iter().map(|v| v.0)),
    );
    let (y_lo, mut y_hi) = extent(&mut pts().map(|(_, y)| y).chain(p.markers.iter().map(|m| m.y)));
    if p.legend_headroom > 0.0 {
        y_hi += p.legend_headroom * (y_hi - y_lo).max(f64::MIN_POSITIVE.max(y_hi.abs() * 1e-3));
    }
    (
        Axis::new(x_lo, x_hi, false, X_TICKS),
        Axis::new(y_lo, y_hi, true, Y_TICKS),
    )
}

/// The chart with its caption, axis descriptions, ticks and grid drawn.
fn draw_axes<'a, 'b>(
    p: &Panel,
    area: &'a DrawingArea<SVGBackend<'b>, Shift>,
    x_axis: &Axis,
    y_axis: &Axis,
) -> Result<Chart<'a, 'b>, PlotError> {
    // Room for the tick labels plus the axis description, and no more.
    let widest_y = y_axis
        .ticks
        .iter()
        .map(|v| text_width(&y_axis.format(*v), TICK_SIZE))
        .fold(0.0, f64::max);
    let y_area = (widest_y * 0.9 + DESC_SIZE + 22.0).ceil() as u32;
    let x_area = (TICK_SIZE + DESC_SIZE + 24.0).ceil() as u32;

    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, (FONT, TITLE_SIZE))
        .margin_top(10)
        .margin_bottom(14)
        .margin_left(16)
        .margin_right(40)
        .x_label_area_size(x_area)
        .y_label_area_size(y_area)
        .build_cartesian_2d(x_axis.lo..x_axis.hi, y_axis.lo..y_axis.hi)
        .map_err(render_err)?;

    let fx = |v: &f64| x_axis.format(*v);
    let fy = |v: &f64| y_axis.format(*v);
    chart
        .configure_mesh()
        .x_desc(&p.x_label)
        .y_desc(&p.y_label)
        .x_labels(x_axis.ticks.len())
        .y_labels(y_axis.ticks.len())
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .max_light_lines(0)
        .bold_line_style(RGBColor(228, 228, 228).stroke_width(1))
        .axis_style(BLACK.stroke_width(2))
        .set_all_tick_mark_size(6)
        .label_style((FONT, TICK_SIZE))
        .axis_desc_style((FONT, DESC_SIZE))
        .draw()
        .map_err(render_err)?;
    Ok(chart)
}

/// Pixel geometry of a drawn chart, for legend and label placement.
struct Geometry {
    /// The plot area.
    plot: Rect,
    /// Line samples: every point plus 8 more per segment.
    line_px: Vec<(f64, f64)>,
    /// The markers, in the order of [`Panel::markers`].
    marker_px: Vec<(f64, f64)>,
}

impl Geometry {
    fn of(p: &Panel, chart: &Chart<'_, '_>) -> Self {
        let (xr, yr) = chart.plotting_area().get_pixel_range();
        let plot = Rect {
            x0: f64::from(xr.start),
            y0: f64::from(yr.start),
            x1: f64::from(xr.end),
            y1: f64::from(yr.end),
        };
        let px = |x: f64, y: f64| {
            let (a, b) = chart.backend_coord(&(x, y));
            (f64::from(a), f64::from(b))
        };
        let mut line_px: Vec<(f64, f64)> = Vec::new();
        for s in &p.series {
            for w in s.points.windows(2) {
                for k in 0..8 {
                    let t = f64::from(k) / 8.0;
                    line_px.push(px(
                        w[0].0 + t * (w[1].0 - w[0].0),
                        w[0].1 + t * (w[1].1 - w[0].1),
                    ));
                }
            }
            if let Some(&(x, y)) = s.points.last() {
                line_px.push(px(x, y));
            }
        }
        let marker_px: Vec<(f64, f64)> = p.markers.iter().map(|m| px(m.x, m.y)).collect();
        Self {
            plot,
            line_px,
            marker_px,
        }
    }
}

/// Grey of vertical lines, their labels and leader lines.
const GREY: RGBColor = RGBColor(80, 80, 80);

/// Dashed vertical lines over the whole y axis, labelled at the top (left of the line in the
/// right 40 % of the plot, right of it elsewhere).
fn draw_vlines(
    p: &Panel,
    chart: &mut Chart<'_, '_>,
    x_axis: &Axis,
    y_axis: &Axis,
) -> Result<(), PlotError> {
    for (x, label) in &p.vlines {
        chart
            .draw_series(DashedLineSeries::new(
                [(*x, y_axis.lo), (*x, y_axis.hi)],
                10,
                6,
                GREY.stroke_width(2),
            ))
            .map_err(render_err)?;
        let right_half = (x - x_axis.lo) / (x_axis.hi - x_axis.lo) > 0.6;
        let (h, dx) = if right_half {
            (HPos::Right, -8)
        } else {
            (HPos::Left, 8)
        };
        let style = TextStyle::from((FONT, MARKER_SIZE).into_font())
            .color(&GREY)
            .pos(Pos::new(h, VPos::Top));
        chart
            .draw_series(std::iter::once(
                EmptyElement::at((*x, y_axis.hi)) + Text::new(label.clone(), (dx, 8), style),
            ))
            .map_err(render_err)?;
    }
    Ok(())
}

/// One line per series in the palette's colours (a single point is a dot), each with its
/// legend entry.
fn draw_series(p: &Panel, chart: &mut Chart<'_, '_>) -> Result<(), PlotError> {
    for (i, s) in p.series.iter().enumerate() {
        let color = PALETTE[s.colour.unwrap_or(i) % PALETTE.len()];
        let line = color.stroke_width(if s.dashed { 2 } else { 3 });
        let drawn = if s.points.len() == 1 {
            chart.draw_series(
                s.points
                    .iter()
                    .map(|&pt| Circle::new(pt, 5, color.filled())),
            )
        } else if s.dashed {
            chart.draw_series(DashedLineSeries::new(s.points.iter().copied(), 9, 6, line))
        } else {
            chart.draw_series(LineSeries::new(s.points.iter().copied(), line))
        };
        let drawn = drawn.map_err(render_err)?;
        if s.unlabelled {
            continue;
        }
        let dashed = s.dashed;
        drawn.label(s.name.clone()).legend(move |(x, y)| {
            let pts = if dashed {
                vec![(x, y), (x + 12, y)]
            } else {
                vec![(x, y), (x + 36, y)]
            };
            PathElement::new(pts, line)
        });
    }
    Ok(())
}

/// Legend corner and pixel box: the requested corner, or the one covering the fewest line
/// samples and markers (ties: upper right, upper left, lower right, lower left).
fn legend_place(p: &Panel, g: &Geometry) -> (LegendPos, Rect) {
    let longest = p
        .series
        .iter()
        .map(|s| text_width(&s.name, LEGEND_SIZE))
        .fold(0.0, f64::max);
    let (lw, lh) = (
        longest + f64::from(LEGEND_LINE + 2 * LEGEND_MARGIN),
        p.series.iter().filter(|s| !s.unlabelled).count() as f64 * LEGEND_SIZE * 1.25
            + f64::from(2 * LEGEND_MARGIN),
    );
    let position = match p.legend {
        LegendPos::Auto => auto_legend(&g.plot, (lw, lh), &g.line_px, &g.marker_px),
        fixed => fixed,
    };
    (position, legend_box(&g.plot, (lw, lh), position))
}

/// Marker labels: for each marker, the first candidate position that stays in the plot and
/// clear of the legend, the other labels and the other markers, preferring positions that
/// cover few line samples; then the marker itself, with a leader line to a distant label.
fn draw_markers(
    p: &Panel,
    chart: &mut Chart<'_, '_>,
    g: &Geometry,
    legend_rect: &Rect,
) -> Result<(), PlotError> {
    let (plot, line_px, marker_px) = (&g.plot, &g.line_px, &g.marker_px);
    let label_h = MARKER_SIZE / 1.24 * 1.3;
    let mut placed: Vec<Rect> = Vec::new();
    // Topmost marker first: it takes the space above, the others fit below.
    let mut order: Vec<usize> = (0..p.markers.len()).collect();
    order.sort_by(|&a, &b| marker_px[a].1.total_cmp(&marker_px[b].1));
    for (m, &(mx, my)) in order.iter().map(|&i| (&p.markers[i], &marker_px[i])) {
        let w = text_width(&m.label, MARKER_SIZE) * 0.88 + 8.0;
        let g = 10.0;
        // (offset of the label's top left corner, distance level)
        let mut candidates: Vec<((f64, f64), usize)> = Vec::new();
        for k in 0..6 {
            let lift = k as f64 * (label_h + 4.0);
            candidates.extend(
                [
                    (g, -g - label_h - lift),
                    (-g - w, -g - label_h - lift),
                    (g, g + lift),
                    (-g - w, g + lift),
                ]
                .map(|c| (c, k)),
            );
            if k == 0 {
                candidates.extend(
                    [(g + 2.0, -label_h / 2.0), (-g - 2.0 - w, -label_h / 2.0)].map(|c| (c, 0)),
                );
            }
        }
        let rect_at = |(dx, dy): (f64, f64)| Rect {
            x0: mx + dx,
            y0: my + dy,
            x1: mx + dx + w,
            y1: my + dy + label_h,
        };
        let legend_zone = Rect {
            x0: legend_rect.x0 - 6.0,
            y0: legend_rect.y0 - 6.0,
            x1: legend_rect.x1 + 6.0,
            y1: legend_rect.y1 + 6.0,
        };
        let score = |(i, &(c, k)): (usize, &((f64, f64), usize))| {
            let r = rect_at(c);
            let near = (mx.clamp(r.x0, r.x1), my.clamp(r.y0, r.y1));
            let others = marker_px.iter().filter(|q| **q != (mx, my));
            let blocked = !r.inside(plot)
                || r.overlaps(&legend_zone)
                || placed.iter().any(|o| o.overlaps(&r))
                || marker_px.iter().any(|&q| {
                    r.overlaps(&Rect {
                        x0: q.0 - 9.0,
                        y0: q.1 - 9.0,
                        x1: q.0 + 9.0,
                        y1: q.1 + 9.0,
                    })
                })
                // The leader line must not run through another marker.
                || others.clone().any(|&q| seg_dist(q, (mx, my), near) < 10.0);
            let cover = line_px.iter().filter(|q| r.contains(**q)).count();
            (blocked, cover + 40 * k + i % 6)
        };
        let best = candidates
            .iter()
            .enumerate()
            .min_by_key(|&c| score(c))
            .map_or((g, -g - label_h), |(_, c)| c.0);
        let r = rect_at(best);
        placed.push(r);
        draw_marker(chart, m, best, (w, label_h), g)?;
    }
    Ok(())
}

/// One marker: its label box at pixel offset `(dx, dy)` of size `(w, h)`, a leader line when
/// the box is farther than `2 × gap` from the point, and the ringed dot.
fn draw_marker(
    chart: &mut Chart<'_, '_>,
    m: &Marker,
    (dx, dy): (f64, f64),
    (w, h): (f64, f64),
    gap: f64,
) -> Result<(), PlotError> {
    let (dx, dy) = (dx as i32, dy as i32);
    let (w, h) = (w as i32, h as i32);
    let style =
        TextStyle::from((FONT, MARKER_SIZE).into_font()).pos(Pos::new(HPos::Left, VPos::Top));
    // A leader line when the label sits away from the point.
    let near = ((0i32).clamp(dx, dx + w), (0i32).clamp(dy, dy + h));
    let far = f64::from(near.0).hypot(f64::from(near.1)) > 2.0 * gap;
    let leader = PathElement::new(
        vec![(0, 0), if far { near } else { (0, 0) }],
        GREY.stroke_width(1),
    );
    chart
        .draw_series(std::iter::once(
            EmptyElement::at((m.x, m.y))
                + leader
                + Rectangle::new([(dx, dy), (dx + w, dy + h)], WHITE.mix(0.8).filled())
                + Text::new(m.label.clone(), (dx + 4, dy + 2), style)
                + Circle::new((0, 0), 7, WHITE.filled())
                + Circle::new((0, 0), 7, BLACK.stroke_width(2))
                + Circle::new((0, 0), 3, BLACK.filled()),
        ))
        .map_err(render_err)?;
    Ok(())
}

/// The legend box in `position` (plotters draws it from the series' labels).
fn draw_legend<'a, 'b: 'a>(
    chart: &mut Chart<'a, 'b>,
    position: LegendPos,
) -> Result<(), PlotError> {
    chart
        .configure_series_labels()
        .position(match position {
            LegendPos::UpperLeft => SeriesLabelPosition::UpperLeft,
            LegendPos::LowerLeft => SeriesLabelPosition::LowerLeft,
            LegendPos::LowerRight => SeriesLabelPosition::LowerRight,
            LegendPos::UpperRight | LegendPos::Auto => SeriesLabelPosition::UpperRight,
        })
        .margin(LEGEND_MARGIN)
        .legend_area_size(LEGEND_LINE)
        .label_font((FONT, LEGEND_SIZE))
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK.mix(0.6))
        .draw()
        .map_err(render_err)?;
    Ok(())
}

/// Pixel box of a `w × h` legend in corner `pos` of `plot` (plotters puts it
/// 5 px from the corner).
fn legend_box(plot: &Rect, (w, h): (f64, f64), pos: LegendPos) -> Rect {
    let left = matches!(pos, LegendPos::UpperLeft | LegendPos::LowerLeft);
    let upper = !matches!(pos, LegendPos::LowerLeft | LegendPos::LowerRight);
    let x0 = if left {
        plot.x0 + 5.0
    } else {
        plot.x1 - 5.0 - w
    };
    let y0 = if upper {
        plot.y0 + 5.0
    } else {
        plot.y1 - 5.0 - h
    };
    Rect {
        x0,
        y0,
        x1: x0 + w,
        y1: y0 + h,
    }
}

/// The corner whose legend box covers the fewest line samples (a marker
/// counts as 1000 samples); ties go to upper right, upper left, lower right,
/// lower left.
fn auto_legend(
    plot: &Rect,
    size: (f64, f64),
    line_px: &[(f64, f64)],
    marker_px: &[(f64, f64)],
) -> LegendPos {
    [
        LegendPos::UpperRight,
        LegendPos::UpperLeft,
        LegendPos::LowerRight,
        LegendPos::LowerLeft,
    ]
    .into_iter()
    .min_by_key(|&pos| {
        let b = legend_box(plot, size, pos);
        let lines = line_px.iter().filter(|q| b.contains(**q)).count();
        let markers = marker_px.iter().filter(|q| b.contains(**q)).count();
        lines + 1000 * markers
    })
    .unwrap_or(LegendPos::UpperRight)
}

/// Distance from point `q` to the segment `a`–`b`, in pixels.
fn seg_dist(q: (f64, f64), a: (f64, f64), b: (f64, f64)) -> f64 {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let len2 = dx * dx + dy * dy;
    let t = if len2 == 0.0 {
        0.0
    } else {
        (((q.0 - a.0) * dx + (q.1 - a.1) * dy) / len2).clamp(0.0, 1.0)
    };
    (q.0 - a.0 - t * dx).hypot(q.1 - a.1 - t * dy)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Render `fig` and write it to `path`: a render error leaves no file.
    fn write_svg(fig: &Figure, path: &Path) -> Result<(), PlotError> {
        let svg = render_svg(fig)?;
        write_atomic(path, svg.as_bytes())
    }

    fn sweep_panel() -> Panel {
        let curve = |peak: f64, scale: f64| {
            (50..=150)
                .map(|v| {
                    let v = f64::from(v);
                    (v, scale * (1.0 - ((v - peak) / 120.0).powi(2)))
                })
                .collect::<Vec<_>>()
        };
        let mut p = Panel::new(
            "Total endurance over battery life",
            "cruise speed (km/h)",
            "total endurance (h)",
        );
        p.series = vec![
            Series::new("linear", curve(99.8, 8408.0)),
            Series::new("sqrt", curve(99.8, 9347.0)),
            Series::new("sqrt-exp", curve(99.8, 7797.0)),
        ];
        p.markers = vec![Marker::new(99.8, 9347.0, "optimum 99.8 km/h, 9347 h")];
        p
    }

    fn parse(svg: &str) -> roxmltree::Document<'_> {
        roxmltree::Document::parse(svg).expect("rendered SVG is well-formed XML")
    }

    fn texts(doc: &roxmltree::Document<'_>) -> Vec<String> {
        doc.descendants()
            .filter(|n| n.has_tag_name("text"))
            .map(|n| n.text().unwrap_or("").trim().to_string())
            .collect()
    }

    #[test]
    fn single_panel_is_valid_svg_with_all_labels() {
        let svg = render_svg(&Figure::single(sweep_panel())).unwrap();
        let doc = parse(&svg);
        assert_eq!(doc.root_element().tag_name().name(), "svg");
        let t = texts(&doc);
        for want in [
            "Total endurance over battery life",
            "cruise speed (km/h)",
            "total endurance (h)",
            "linear",
            "sqrt",
            "sqrt-exp",
            "optimum 99.8 km/h, 9347 h",
        ] {
            assert!(
                t.iter().any(|s| s == want),
                "missing text {want:?} in {t:?}"
            );
        }
        // Ticks are formatted numbers, and three distinct line colours appear.
        assert!(t.iter().any(|s| s == "100"), "no 100 km/h tick in {t:?}");
        let strokes: std::collections::BTreeSet<_> = doc
            .descendants()
            .filter(|n| n.has_tag_name("polyline"))
            .filter_map(|n| n.attribute("stroke"))
            .collect();
        assert!(strokes.len() >= 3, "line colours {strokes:?}");
    }

    #[test]
    fn two_panel_figure_with_crossover_line() {
        let mut a = Panel::new("(a) Flights", "cruise speed (km/h)", "flights");
        a.series = vec![
            Series::new(
                "linear",
                vec![(120.0, 6000.0), (146.0, 7000.0), (170.0, 7600.0)],
            ),
            Series::new(
                "sqrt",
                vec![(120.0, 8000.0), (146.0, 7000.0), (170.0, 5000.0)],
            ),
        ];
        a.vlines = vec![(146.0, "crossover 146 km/h".into())];
        let mut b = Panel::new(
            "(b) DOD history at 146 km/h",
            "flight",
            "depth of discharge (%)",
        );
        b.series = vec![Series::new("sqrt", vec![(1.0, 40.0), (7000.0, 50.0)])];
        for layout in [Layout::SideBySide, Layout::Stacked] {
            let fig = Figure {
                panels: vec![a.clone(), b.clone()],
                layout,
            };
            let svg = render_svg(&fig).unwrap();
            let doc = parse(&svg);
            let t = texts(&doc);
            for want in [
                "(a) Flights",
                "(b) DOD history at 146 km/h",
                "crossover 146 km/h",
                "depth of discharge (%)",
                "flight",
                "flights",
            ] {
                assert!(t.iter().any(|s| s == want), "missing {want:?} in {t:?}");
            }
            let width: f64 = doc
                .root_element()
                .attribute("width")
                .unwrap()
                .parse()
                .unwrap();
            let height: f64 = doc
                .root_element()
                .attribute("height")
                .unwrap()
                .parse()
                .unwrap();
            match layout {
                Layout::SideBySide => assert!(width > height),
                Layout::Stacked => assert!(height > width),
            }
        }
    }

    #[test]
    fn text_is_escaped() {
        let mut p = sweep_panel();
        p.series[0].name = "a<b & \"c\"".into();
        let doc_src = render_svg(&Figure::single(p)).unwrap();
        let t = texts(&parse(&doc_src));
        assert!(t.iter().any(|s| s == "a<b & \"c\""));
    }

    #[test]
    fn write_svg_writes_the_file() {
        let dir = std::env::temp_dir().join(format!("eaplan-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("fig.svg");
        write_svg(&Figure::single(sweep_panel()), &path).unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        parse(&svg);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// F9: the write replaces the file whole and leaves no temporary file behind, also when it
    /// fails.
    #[test]
    fn f9_writes_are_atomic_and_clean() {
        let dir = std::env::temp_dir().join(format!("eaplan-plot-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("fig.svg");
        std::fs::write(&path, "old").unwrap();
        write_atomic(&path, b"new").unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "new");
        // A directory in the way: the write fails, the directory and nothing else remains.
        let blocked = dir.join("sub.svg");
        std::fs::create_dir(&blocked).unwrap();
        assert!(matches!(
            write_atomic(&blocked, b"x"),
            Err(PlotError::Write { .. })
        ));
        let mut left: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        left.sort();
        assert_eq!(left, ["fig.svg", "sub.svg"]);
        // A path that names no file is refused.
        assert!(matches!(
            write_atomic(Path::new(""), b"x"),
            Err(PlotError::Write { .. })
        ));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn unwritable_path_is_a_one_line_error() {
        let path = Path::new("/nonexistent-eaplan-dir/sub/fig.svg");
        let err = write_svg(&Figure::single(sweep_panel()), path).unwrap_err();
        assert!(matches!(err, PlotError::Write { .. }), "{err:?}");
        let msg = err.to_string();
        assert!(msg.contains("/nonexistent-eaplan-dir/sub/fig.svg"), "{msg}");
        assert!(msg.contains("No such file or directory"), "{msg}");
        assert!(!msg.contains('\n'), "{msg}");

        // A directory is not a file either.
        let err = write_svg(&Figure::single(sweep_panel()), &std::env::temp_dir()).unwrap_err();
        assert!(matches!(err, PlotError::Write { .. }), "{err:?}");
    }

    #[test]
    fn empty_data_is_rejected() {
        assert!(matches!(
            render_svg(&Figure::default()),
            Err(PlotError::NoPanels)
        ));

        let p = Panel::new("t", "x", "y");
        let err = render_svg(&Figure::single(p)).unwrap_err();
        assert_eq!(err.to_string(), "plot panel 't' has no data series");

        let mut p = sweep_panel();
        p.series[1].points.clear();
        let err = render_svg(&Figure::single(p)).unwrap_err();
        assert_eq!(
            err.to_string(),
            "plot panel 'Total endurance over battery life': series 'sqrt' has no points"
        );
    }

    #[test]
    fn render_error_leaves_no_file() {
        let dir = std::env::temp_dir().join(format!("eaplan-plot-err-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("fig.svg");
        let err = write_svg(&Figure::default(), &path).unwrap_err();
        assert!(matches!(err, PlotError::NoPanels));
        assert!(!path.exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn non_finite_values_are_rejected() {
        let mut p = sweep_panel();
        p.series[2].points[5].1 = f64::NAN;
        let msg = render_svg(&Figure::single(p)).unwrap_err().to_string();
        assert!(msg.contains("point 5 of series 'sqrt-exp'"), "{msg}");
        assert!(msg.contains("NaN"), "{msg}");

        let mut p = sweep_panel();
        p.markers[0].x = f64::INFINITY;
        let msg = render_svg(&Figure::single(p)).unwrap_err().to_string();
        assert!(msg.contains("marker 'optimum"), "{msg}");

        let mut p = sweep_panel();
        p.vlines.push((f64::NEG_INFINITY, "x".into()));
        assert!(matches!(
            render_svg(&Figure::single(p)),
            Err(PlotError::NonFinite { .. })
        ));
    }

    #[test]
    fn degenerate_ranges_still_render() {
        // One point, and a flat line: no zero-width axis, no panic.
        let mut p = Panel::new("one", "x (m)", "y (s)");
        p.series = vec![Series::new("only", vec![(3.0, 5.0)])];
        parse(&render_svg(&Figure::single(p)).unwrap());
        let mut p = Panel::new("flat", "x (m)", "y (s)");
        p.series = vec![Series::new("flat", vec![(0.0, 0.0), (1.0, 0.0)])];
        parse(&render_svg(&Figure::single(p)).unwrap());
    }

    #[test]
    fn axes_and_ticks_are_nice() {
        let a = Axis::new(50.0, 150.0, false, 10);
        assert_eq!((a.lo, a.hi), (50.0, 150.0));
        assert_eq!(a.ticks.first(), Some(&50.0));
        assert_eq!(a.ticks.last(), Some(&150.0));
        assert_eq!(a.decimals, 0);
        // A y axis is padded and rounded out to whole ticks.
        let a = Axis::new(0.81, 1.0, true, 8);
        assert!(a.lo <= 0.81 - 0.0076 && a.hi >= 1.0076, "{a:?}");
        assert_eq!(a.format(0.85), "0.85");
        // Non-negative data are never padded below zero.
        assert_eq!(Axis::new(0.0, 7000.0, true, 8).lo, 0.0);
        let big = Axis::new(0.0, 985_000.0, true, 8);
        assert_eq!(big.format(985_000.0), "985,000");
        assert_eq!(big.format(5000.0), "5,000");
        assert_eq!(Axis::new(0.0, 7000.0, true, 8).format(7000.0), "7000");
        assert_eq!(format_tick(-12_345.0, 0, true), "-12,345");
        assert_eq!(format_tick(-0.0, 1, false), "0.0");
        assert_eq!(format_tick(-0.25, 2, false), "-0.25");
        assert_eq!(nice_step(0.3), 0.5);
        assert_eq!(nice_step(12.0), 20.0);
    }

    #[test]
    fn legend_avoids_the_data() {
        // A rising diagonal fills the upper right and lower left corners.
        let plot = Rect {
            x0: 0.0,
            y0: 0.0,
            x1: 800.0,
            y1: 500.0,
        };
        let line: Vec<_> = (0..=800)
            .map(|i| (f64::from(i), 500.0 - f64::from(i) * 0.625))
            .collect();
        let pos = auto_legend(&plot, (200.0, 100.0), &line, &[]);
        assert!(matches!(pos, LegendPos::UpperLeft), "{pos:?}");
        // A marker in the upper left pushes it on.
        let pos = auto_legend(&plot, (200.0, 100.0), &line, &[(50.0, 50.0)]);
        assert!(matches!(pos, LegendPos::LowerRight), "{pos:?}");
    }

    #[test]
    fn marker_labels_do_not_overlap() {
        // Three optima close together (as in the paper's Fig. 4).
        let mut p = sweep_panel();
        p.markers = vec![
            Marker::new(111.0, 9300.0, "sqrt: 9.85e5 km at 111 km/h"),
            Marker::new(116.0, 8300.0, "linear: 9.07e5 km at 116 km/h"),
            Marker::new(120.0, 7700.0, "sqrt-exp: 8.59e5 km at 120 km/h"),
        ];
        let svg = render_svg(&Figure::single(p)).unwrap();
        let doc = parse(&svg);
        let boxes: Vec<(f64, f64)> = doc
            .descendants()
            .filter(|n| n.has_tag_name("text"))
            .filter(|n| n.text().unwrap_or("").contains(" at 1"))
            .map(|n| {
                let y: f64 = n.attribute("y").unwrap().parse().unwrap();
                let x: f64 = n.attribute("x").unwrap().parse().unwrap();
                (x, y)
            })
            .collect();
        assert_eq!(boxes.len(), 3);
        for (i, a) in boxes.iter().enumerate() {
            for b in &boxes[i + 1..] {
                // Labels are ~21 px tall: distinct rows, or far apart sideways.
                assert!(
                    (a.1 - b.1).abs() >= 18.0 || (a.0 - b.0).abs() >= 300.0,
                    "{boxes:?}"
                );
            }
        }
    }
}
