//! Small SVG line plots (linear or log axes) for reports: no fonts, no system libraries, and
//! the output is plain text that diffs well in git.

use std::fmt::Write;

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Style {
    /// Connected line.
    Line,
    /// Dashed reference line.
    Dashed,
    /// Markers only.
    Points,
    /// Markers joined by a line.
    LinePoints,
}

/// One curve: points `(x, y)`, optional symmetric error bars in y.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend entry.
    pub name: String,
    /// The points.
    pub points: Vec<(f64, f64)>,
    /// Error bars (same length as `points`) or empty.
    pub errors: Vec<f64>,
    /// Drawing style.
    pub style: Style,
}

impl Series {
    /// A series without error bars.
    pub fn new(name: impl Into<String>, points: Vec<(f64, f64)>, style: Style) -> Self {
        Self {
            name: name.into(),
            points,
            errors: Vec::new(),
            style,
        }
    }

    /// Adds error bars.
    pub fn with_errors(mut self, errors: Vec<f64>) -> Self {
        self.errors = errors;
        self
    }
}

/// A plot.
#[derive(Debug, Clone, Default)]
pub struct Plot {
    /// Title above the frame.
    pub title: String,
    /// x-axis label.
    pub xlabel: String,
    /// y-axis label.
    pub ylabel: String,
    /// Logarithmic x axis.
    pub logx: bool,
    /// Logarithmic y axis.
    pub logy: bool,
    /// The curves.
    pub series: Vec<Series>,
}

/// A point in pixels with its error bar's ends in pixels.
type Mapped = (f64, f64, Option<(f64, f64)>);

const COLOURS: [&str; 8] = [
    "#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf",
];
const W: f64 = 720.0;
const H: f64 = 480.0;
const L: f64 = 80.0;
const R: f64 = 190.0;
const T: f64 = 40.0;
const B: f64 = 60.0;

fn nice_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let span = hi - lo;
    if span.is_nan() || span <= 0.0 {
        return vec![lo];
    }
    let raw = span / 6.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| span / s <= 7.0)
        .unwrap_or(10.0 * mag);
    let mut t = (lo / step).ceil() * step;
    let mut out = Vec::new();
    while t <= hi + 1e-9 * step {
        out.push(if t.abs() < 1e-12 * step { 0.0 } else { t });
        t += step;
    }
    out
}

fn fmt_tick(v: f64, log: bool) -> String {
    if log {
        let e = v.round() as i32;
        match e {
            0 => "1".into(),
            1 => "10".into(),
            _ => format!("1e{e}"),
        }
    } else if v != 0.0 && (v.abs() >= 1e4 || v.abs() < 1e-2) {
        format!("{v:.0e}")
    } else {
        let s = format!("{v:.4}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

impl Plot {
    fn transform(&self, x: f64, y: f64) -> Option<(f64, f64)> {
        let x = if self.logx {
            (x > 0.0).then(|| x.log10())?
        } else {
            x
        };
        let y = if self.logy {
            (y > 0.0).then(|| y.log10())?
        } else {
            y
        };
        (x.is_finite() && y.is_finite()).then_some((x, y))
    }

    /// Renders the plot as an SVG document.
    pub fn svg(&self) -> String {
        let pts: Vec<(f64, f64)> = self
            .series
            .iter()
            .flat_map(|s| s.points.iter().filter_map(|&(x, y)| self.transform(x, y)))
            .collect();
        let (mut x0, mut x1, mut y0, mut y1) = pts.iter().fold(
            (
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::INFINITY,
                f64::NEG_INFINITY,
            ),
            |(a, b, c, d), &(x, y)| (a.min(x), b.max(x), c.min(y), d.max(y)),
        );
        if !x0.is_finite() {
            (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
        }
        let pad = |lo: f64, hi: f64, log: bool| {
            if log {
                (
                    lo.floor(),
                    if hi.ceil() > lo.floor() {
                        hi.ceil()
                    } else {
                        lo.floor() + 1.0
                    },
                )
            } else if hi > lo {
                let p = 0.05 * (hi - lo);
                (lo - p, hi + p)
            } else {
                (lo - 0.5 * lo.abs().max(1.0), hi + 0.5 * hi.abs().max(1.0))
            }
        };
        let (x0, x1) = pad(x0, x1, self.logx);
        let (y0, y1) = pad(y0, y1, self.logy);
        let px = |x: f64| L + (x - x0) / (x1 - x0) * (W - L - R);
        let py = |y: f64| H - B - (y - y0) / (y1 - y0) * (H - T - B);
        let mut s = String::new();
        let _ = write!(
            s,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" viewBox="0 0 {W} {H}" font-family="sans-serif" font-size="12">
<rect width="{W}" height="{H}" fill="white"/>
<text x="{}" y="22" text-anchor="middle" font-size="15">{}</text>
"#,
            (L + W - R) / 2.0,
            esc(&self.title)
        );
        let ticks = |lo: f64, hi: f64, log: bool| {
            if log {
                (lo as i32..=hi as i32).map(f64::from).collect()
            } else {
                nice_ticks(lo, hi)
            }
        };
        for t in ticks(x0, x1, self.logx) {
            let x = px(t);
            let _ = writeln!(
                s,
                r##"<line x1="{x:.1}" y1="{:.1}" x2="{x:.1}" y2="{:.1}" stroke="#e5e5e5"/><text x="{x:.1}" y="{:.1}" text-anchor="middle">{}</text>"##,
                T,
                H - B,
                H - B + 18.0,
                fmt_tick(t, self.logx)
            );
        }
        for t in ticks(y0, y1, self.logy) {
            let y = py(t);
            let _ = writeln!(
                s,
                r##"<line x1="{L}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="#e5e5e5"/><text x="{:.1}" y="{:.1}" text-anchor="end">{}</text>"##,
                W - R,
                L - 6.0,
                y + 4.0,
                fmt_tick(t, self.logy)
            );
        }
        let _ = writeln!(
            s,
            r#"<rect x="{L}" y="{T}" width="{}" height="{}" fill="none" stroke="black"/>
<text x="{}" y="{}" text-anchor="middle">{}</text>
<text x="18" y="{}" text-anchor="middle" transform="rotate(-90 18 {})">{}</text>"#,
            W - L - R,
            H - T - B,
            (L + W - R) / 2.0,
            H - 16.0,
            esc(&self.xlabel),
            (T + H - B) / 2.0,
            (T + H - B) / 2.0,
            esc(&self.ylabel)
        );
        for (k, series) in self.series.iter().enumerate() {
            let c = COLOURS[k % COLOURS.len()];
            let mapped: Vec<Mapped> = series
                .points
                .iter()
                .enumerate()
                .filter_map(|(m, &(x, y))| {
                    let e = series.errors.get(m).copied();
                    self.transform(x, y).map(|(a, b)| (a, b, e.map(|e| (y, e))))
                })
                .map(|(a, b, e)| (px(a), py(b), e.map(|(y, e)| self.err_px(y, e, &py))))
                .collect();
            if matches!(
                series.style,
                Style::Line | Style::Dashed | Style::LinePoints
            ) && mapped.len() > 1
            {
                let d: Vec<String> = mapped
                    .iter()
                    .map(|(x, y, _)| format!("{x:.1},{y:.1}"))
                    .collect();
                let dash = if series.style == Style::Dashed {
                    r#" stroke-dasharray="6 4""#
                } else {
                    ""
                };
                let _ = writeln!(
                    s,
                    r#"<polyline points="{}" fill="none" stroke="{c}" stroke-width="1.6"{dash}/>"#,
                    d.join(" ")
                );
            }
            for (x, y, e) in &mapped {
                if let Some((lo, hi)) = e {
                    let _ = writeln!(
                        s,
                        r#"<line x1="{x:.1}" y1="{lo:.1}" x2="{x:.1}" y2="{hi:.1}" stroke="{c}"/>"#
                    );
                }
                if matches!(series.style, Style::Points | Style::LinePoints) {
                    let _ = writeln!(s, r#"<circle cx="{x:.1}" cy="{y:.1}" r="3" fill="{c}"/>"#);
                }
            }
            let ly = T + 14.0 + 18.0 * k as f64;
            let lx = W - R + 12.0;
            let _ = writeln!(
                s,
                r#"<line x1="{lx}" y1="{ly}" x2="{}" y2="{ly}" stroke="{c}" stroke-width="2"{}/><text x="{}" y="{}">{}</text>"#,
                lx + 22.0,
                if series.style == Style::Dashed {
                    r#" stroke-dasharray="6 4""#
                } else {
                    ""
                },
                lx + 28.0,
                ly + 4.0,
                esc(&series.name)
            );
        }
        s.push_str("</svg>\n");
        s
    }

    fn err_px(&self, y: f64, e: f64, py: &impl Fn(f64) -> f64) -> (f64, f64) {
        let lo = y - e;
        let hi = y + e;
        let t = |v: f64| {
            if self.logy {
                if v > 0.0 {
                    v.log10()
                } else {
                    f64::NEG_INFINITY
                }
            } else {
                v
            }
        };
        let lo = t(lo);
        let lo = if lo.is_finite() { py(lo) } else { H - B };
        (lo, py(t(hi)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_plot_has_one_polyline_per_line_series_and_skips_non_positive_points() {
        let p = Plot {
            title: "t".into(),
            logx: true,
            logy: true,
            series: vec![
                Series::new("a", vec![(1.0, 1.0), (10.0, 0.1), (0.0, 5.0)], Style::Line),
                Series::new("b", vec![(2.0, 2.0)], Style::Points),
            ],
            ..Plot::default()
        };
        let svg = p.svg();
        assert_eq!(svg.matches("<polyline").count(), 1);
        assert_eq!(svg.matches("<circle").count(), 1);
        assert!(svg.starts_with("<svg") && svg.ends_with("</svg>\n"));
    }
}
