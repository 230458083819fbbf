//! Inline SVG charts: one plot area with axes, ticks, unit labels and a legend above the plot
//! area (never over the data). Every drawn datum has the class `mark` (counted by the browser
//! test).

use std::fmt::Write as _;

/// Okabe–Ito colours, and for each a greyscale-safe companion (dash or hatch) in [`Style`].
pub const BLUE: &str = "#0072B2";
pub const ORANGE: &str = "#E69F00";
pub const GREEN: &str = "#009E73";
pub const VERMILLION: &str = "#D55E00";
pub const PURPLE: &str = "#CC79A7";
pub const SKY: &str = "#56B4E9";
pub const BLACK: &str = "#000000";

/// Escapes `s` for HTML text and attributes.
pub fn esc(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&#39;"),
            c => o.push(c),
        }
    }
    o
}

/// About five round tick values covering `[lo, hi]`.
pub fn ticks(lo: f64, hi: f64) -> Vec<f64> {
    let span = (hi - lo).abs().max(1e-12);
    let raw = span / 5.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| span / s <= 6.0)
        .unwrap_or(10.0 * mag);
    let first = (lo / step).ceil() * step;
    let mut v = Vec::new();
    let mut x = first;
    while x <= hi + step * 1e-9 && v.len() < 20 {
        v.push(if x.abs() < step * 1e-9 { 0.0 } else { x });
        x += step;
    }
    v
}

/// A tick label: no trailing zeros, thousands separated by a thin space.
pub fn tick_label(x: f64) -> String {
    let s = if x.abs() >= 1000.0 || x == x.round() {
        crate::html::thousands(x.round() as i64)
    } else {
        let s = format!("{x:.3}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    };
    s.replace('-', "−")
}

/// One plot area in an SVG of `W × h` user units.
pub struct Chart {
    pub svg: String,
    x: (f64, f64),
    y: (f64, f64),
    left: f64,
    top: f64,
    w: f64,
    h: f64,
    legend_x: f64,
}

/// Width of every chart, SVG user units (shown at the page width).
pub const W: f64 = 720.0;

impl Chart {
    /// A chart named `name` (`data-chart`), titled by its section, of height `height`, with
    /// data ranges `x` and `y` and the axis labels (with units).
    pub fn new(
        name: &str,
        height: f64,
        x: (f64, f64),
        y: (f64, f64),
        x_label: &str,
        y_label: &str,
    ) -> Self {
        let (left, top, right, bottom) = (64.0, 34.0, 16.0, 44.0);
        let mut c = Chart {
            svg: String::new(),
            x,
            y,
            left,
            top,
            w: W - left - right,
            h: height - top - bottom,
            legend_x: left,
        };
        let _ = write!(
            c.svg,
            "<svg class=\"chart\" data-chart=\"{}\" viewBox=\"0 0 {W} {height}\" role=\"img\" \
             aria-label=\"{}\" xmlns=\"http://www.w3.org/2000/svg\">",
            esc(name),
            esc(y_label)
        );
        c.svg.push_str(
            "<defs><pattern id=\"hatch\" width=\"5\" height=\"5\" patternUnits=\"userSpaceOnUse\" \
             patternTransform=\"rotate(45)\"><rect width=\"5\" height=\"5\" fill=\"#fff\"/>\
             <line x1=\"0\" y1=\"0\" x2=\"0\" y2=\"5\" stroke=\"#E69F00\" stroke-width=\"3\"/>\
             </pattern></defs>",
        );
        // axes and grid
        let (x0, y0) = (c.left, c.top + c.h);
        for t in ticks(y.0, y.1) {
            let py = c.py(t);
            let _ = write!(
                c.svg,
                "<line class=\"grid\" x1=\"{x0:.1}\" y1=\"{py:.1}\" x2=\"{:.1}\" y2=\"{py:.1}\"/>\
                 <text class=\"tick\" x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"end\">{}</text>",
                c.left + c.w,
                x0 - 6.0,
                py + 4.0,
                tick_label(t)
            );
        }
        for t in ticks(x.0, x.1) {
            let px = c.px(t);
            let _ = write!(
                c.svg,
                "<line class=\"axis\" x1=\"{px:.1}\" y1=\"{y0:.1}\" x2=\"{px:.1}\" y2=\"{:.1}\"/>\
                 <text class=\"tick\" x=\"{px:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{}</text>",
                y0 + 5.0,
                y0 + 18.0,
                tick_label(t)
            );
        }
        let _ = write!(
            c.svg,
            "<line class=\"axis\" x1=\"{x0:.1}\" y1=\"{:.1}\" x2=\"{x0:.1}\" y2=\"{y0:.1}\"/>\
             <line class=\"axis\" x1=\"{x0:.1}\" y1=\"{y0:.1}\" x2=\"{:.1}\" y2=\"{y0:.1}\"/>\
             <text class=\"label\" x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{}</text>\
             <text class=\"label\" transform=\"translate(14 {:.1}) rotate(-90)\" \
             text-anchor=\"middle\">{}</text>",
            c.top,
            c.left + c.w,
            c.left + c.w / 2.0,
            y0 + 36.0,
            esc(x_label),
            c.top + c.h / 2.0,
            esc(y_label)
        );
        c
    }

    /// x in data units → SVG.
    pub fn px(&self, x: f64) -> f64 {
        let (a, b) = self.x;
        self.left + (x - a) / (b - a).max(1e-12) * self.w
    }

    /// y in data units → SVG.
    pub fn py(&self, y: f64) -> f64 {
        let (a, b) = self.y;
        self.top + self.h - (y - a) / (b - a).max(1e-12) * self.h
    }

    /// A legend entry above the plot area: a swatch drawn by `swatch` (`x`, `y` of its
    /// middle-left) and the label.
    pub fn legend(&mut self, label: &str, swatch: Swatch) {
        let (x, y) = (self.legend_x, 16.0);
        match swatch {
            Swatch::Line { colour, dash } => {
                let _ = write!(
                    self.svg,
                    "<line x1=\"{x:.1}\" y1=\"{y:.1}\" x2=\"{:.1}\" y2=\"{y:.1}\" stroke=\"{colour}\" \
                     stroke-width=\"2.5\" stroke-dasharray=\"{dash}\"/>",
                    x + 24.0
                );
            }
            Swatch::Fill { fill, stroke } => {
                let _ = write!(
                    self.svg,
                    "<rect x=\"{x:.1}\" y=\"{:.1}\" width=\"24\" height=\"10\" fill=\"{fill}\" \
                     stroke=\"{stroke}\"/>",
                    y - 5.0
                );
            }
        }
        let _ = write!(
            self.svg,
            "<text class=\"legend\" x=\"{:.1}\" y=\"{:.1}\">{}</text>",
            x + 30.0,
            y + 4.0,
            esc(label)
        );
        self.legend_x += 42.0 + 6.6 * label.chars().count() as f64;
    }

    /// A polyline through `pts` (data units).
    pub fn line(&mut self, pts: &[(f64, f64)], colour: &str, dash: &str, title: &str) {
        if pts.is_empty() {
            return;
        }
        self.polyline(pts, colour, dash, title, "2.5");
    }

    /// A thin polyline (a secondary series).
    pub fn line_thin(&mut self, pts: &[(f64, f64)], colour: &str, dash: &str, title: &str) {
        self.polyline(pts, colour, dash, title, "1.2");
    }

    /// The path of [`Chart::line`] and [`Chart::line_thin`], `width` px wide.
    fn polyline(&mut self, pts: &[(f64, f64)], colour: &str, dash: &str, title: &str, width: &str) {
        let d = path(pts.iter().map(|&(x, y)| (self.px(x), self.py(y))));
        let _ = write!(
            self.svg,
            "<path class=\"mark\" d=\"{d}\" fill=\"none\" stroke=\"{colour}\" stroke-width=\"{width}\" \
             stroke-dasharray=\"{dash}\"><title>{}</title></path>",
            esc(title)
        );
    }

    /// A band between `lo` and `hi` over the same xs.
    pub fn band(&mut self, xs: &[f64], lo: &[f64], hi: &[f64], fill: &str, title: &str) {
        if xs.is_empty() {
            return;
        }
        let up = xs.iter().zip(hi).map(|(&x, &y)| (self.px(x), self.py(y)));
        let down = xs
            .iter()
            .zip(lo)
            .rev()
            .map(|(&x, &y)| (self.px(x), self.py(y)));
        let d = path(up.chain(down));
        let _ = write!(
            self.svg,
            "<path class=\"mark\" d=\"{d}Z\" fill=\"{fill}\" fill-opacity=\"0.35\" stroke=\"none\">\
             <title>{}</title></path>",
            esc(title)
        );
    }

    /// A vertical span over the whole plot height from `x0` to `x1` (data units): a region of
    /// the time axis, drawn first so the data stay on top of it; its class is `span` (not a
    /// datum).
    pub fn vspan(&mut self, x0: f64, x1: f64, fill: &str, title: &str) {
        let (a, b) = (self.px(x0), self.px(x1));
        let _ = write!(
            self.svg,
            "<rect class=\"span\" x=\"{a:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"{:.1}\" \
             fill=\"{fill}\" stroke=\"none\"><title>{}</title></rect>",
            self.top,
            (b - a).max(0.0),
            self.h,
            esc(title)
        );
    }

    /// A horizontal reference line at `y` with a label at its right end, inside the plot.
    pub fn hline(&mut self, y: f64, colour: &str, label: &str) {
        let py = self.py(y);
        let _ = write!(
            self.svg,
            "<line class=\"mark\" x1=\"{:.1}\" y1=\"{py:.1}\" x2=\"{:.1}\" y2=\"{py:.1}\" \
             stroke=\"{colour}\" stroke-width=\"1.5\" stroke-dasharray=\"2 3\"/>\
             <text class=\"note\" x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"end\">{}</text>",
            self.left,
            self.left + self.w,
            self.left + self.w - 4.0,
            py - 5.0,
            esc(label)
        );
    }

    /// A bar from `(x0, y0)` to `(x1, y1)` in data units.
    #[allow(clippy::too_many_arguments)]
    pub fn bar(
        &mut self,
        x0: f64,
        x1: f64,
        y0: f64,
        y1: f64,
        fill: &str,
        stroke: &str,
        title: &str,
    ) {
        let (a, b) = (self.px(x0), self.px(x1));
        let (c, d) = (self.py(y0.max(y1)), self.py(y0.min(y1)));
        let _ = write!(
            self.svg,
            "<rect class=\"mark\" x=\"{a:.1}\" y=\"{c:.1}\" width=\"{:.1}\" height=\"{:.1}\" \
             fill=\"{fill}\" stroke=\"{stroke}\" stroke-width=\"0.8\"><title>{}</title></rect>",
            (b - a).max(0.5),
            (d - c).max(0.0),
            esc(title)
        );
    }

    /// Text at data `(x, y)`, `dy` pixels above.
    pub fn text(&mut self, x: f64, y: f64, dy: f64, anchor: &str, s: &str) {
        let _ = write!(
            self.svg,
            "<text class=\"note\" x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"{anchor}\">{}</text>",
            self.px(x),
            self.py(y) - dy,
            esc(s)
        );
    }

    /// Raw SVG in pixel coordinates.
    pub fn raw(&mut self, s: &str) {
        self.svg.push_str(s);
    }

    /// Top of the plot area (pixels).
    pub fn top(&self) -> f64 {
        self.top
    }

    /// The finished `<svg>` element.
    pub fn finish(mut self) -> String {
        self.svg.push_str("</svg>");
        self.svg
    }
}

/// A legend swatch.
pub enum Swatch<'a> {
    /// A line of that colour and dash pattern (`""`: solid).
    Line {
        /// Colour.
        colour: &'a str,
        /// SVG dash array.
        dash: &'a str,
    },
    /// A filled box.
    Fill {
        /// Fill (a colour or `url(#hatch)`).
        fill: &'a str,
        /// Outline.
        stroke: &'a str,
    },
}

fn path(pts: impl Iterator<Item = (f64, f64)>) -> String {
    let mut d = String::new();
    for (i, (x, y)) in pts.enumerate() {
        let _ = write!(d, "{}{x:.1},{y:.1}", if i == 0 { "M" } else { "L" });
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_cover_the_range_with_round_steps() {
        assert_eq!(ticks(0.0, 8.0), vec![0.0, 2.0, 4.0, 6.0, 8.0]);
        assert_eq!(ticks(0.0, 100.0), vec![0.0, 20.0, 40.0, 60.0, 80.0, 100.0]);
        let t = ticks(0.7, 1.0);
        assert!(t.first().unwrap() >= &0.7 && t.last().unwrap() <= &1.0 && t.len() >= 3);
        assert_eq!(tick_label(-2.5), "−2.5");
        assert_eq!(tick_label(12000.0), "12\u{2009}000");
        assert_eq!(esc("<a & \"b\">"), "&lt;a &amp; &quot;b&quot;&gt;");
    }
}
