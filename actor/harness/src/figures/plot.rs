//! A small raster plotter for the results figures: an RGB canvas, an 8×8 bitmap font,
//! line charts with shaded ±std bands and a legend, scatter maps with a colour bar, and
//! grouped bars. Enough for labelled, readable PNGs without a plotting stack.

use std::path::Path;

use crate::error::HarnessError;

/// An RGB colour.
pub type Rgb = [u8; 3];

/// Distinct series colours (colour-blind friendly).
pub const PALETTE: [Rgb; 6] = [
    [0, 114, 178],
    [213, 94, 0],
    [0, 158, 115],
    [204, 121, 167],
    [230, 159, 0],
    [86, 180, 233],
];

const BLACK: Rgb = [0, 0, 0];
const GREY: Rgb = [200, 200, 200];
const WHITE: Rgb = [255, 255, 255];

/// A pixel rectangle.
#[derive(Clone, Copy, Debug)]
pub struct Rect {
    /// Left.
    pub x: i32,
    /// Top.
    pub y: i32,
    /// Width.
    pub w: i32,
    /// Height.
    pub h: i32,
}

/// An RGB image.
#[derive(Clone, Debug)]
pub struct Canvas {
    w: i32,
    h: i32,
    px: Vec<Rgb>,
}

impl Canvas {
    /// A white canvas.
    pub fn new(w: u32, h: u32) -> Canvas {
        Canvas {
            w: w as i32,
            h: h as i32,
            px: vec![WHITE; (w * h) as usize],
        }
    }

    /// Width.
    pub fn width(&self) -> i32 {
        self.w
    }

    /// Height.
    pub fn height(&self) -> i32 {
        self.h
    }

    /// Blends `c` over pixel `(x, y)` with opacity `a`.
    pub fn blend(&mut self, x: i32, y: i32, c: Rgb, a: f32) {
        if x < 0 || y < 0 || x >= self.w || y >= self.h {
            return;
        }
        let p = &mut self.px[(y * self.w + x) as usize];
        for k in 0..3 {
            p[k] = (f32::from(p[k]) * (1.0 - a) + f32::from(c[k]) * a).round() as u8;
        }
    }

    /// Sets pixel `(x, y)`.
    pub fn set(&mut self, x: i32, y: i32, c: Rgb) {
        self.blend(x, y, c, 1.0);
    }

    /// Fills `r` with `c` at opacity `a`.
    pub fn fill(&mut self, r: Rect, c: Rgb, a: f32) {
        for y in r.y..r.y + r.h {
            for x in r.x..r.x + r.w {
                self.blend(x, y, c, a);
            }
        }
    }

    /// A line `width` pixels wide (a square brush along a DDA path).
    pub fn line(&mut self, x0: f32, y0: f32, x1: f32, y1: f32, c: Rgb, width: i32) {
        let n = (x1 - x0).abs().max((y1 - y0).abs()).ceil().max(1.0) as i32;
        let r = (width - 1) / 2;
        for i in 0..=n {
            let t = i as f32 / n as f32;
            let (x, y) = (
                (x0 + (x1 - x0) * t).round() as i32,
                (y0 + (y1 - y0) * t).round() as i32,
            );
            for dy in -r..=r {
                for dx in -r..=r {
                    self.set(x + dx, y + dy, c);
                }
            }
        }
    }

    /// Text at `(x, y)` (top left), `scale` pixels per font pixel.
    pub fn text(&mut self, x: i32, y: i32, s: &str, c: Rgb, scale: i32) {
        self.glyphs(s, c, scale, |k, row, col| {
            (x + (8 * k + col) * scale, y + row * scale)
        });
    }

    /// Text rotated 90° counter-clockwise, reading bottom to top, starting at `(x, y)`
    /// (bottom left).
    pub fn text_up(&mut self, x: i32, y: i32, s: &str, c: Rgb, scale: i32) {
        self.glyphs(s, c, scale, |k, row, col| {
            (x + row * scale, y - (8 * k + col + 1) * scale)
        });
    }

    /// Draws the 8×8 glyphs of `s`; `at(char index, row, col)` places each font pixel.
    fn glyphs(&mut self, s: &str, c: Rgb, scale: i32, at: impl Fn(i32, i32, i32) -> (i32, i32)) {
        for (k, ch) in s.chars().enumerate() {
            let glyph = font8x8::legacy::BASIC_LEGACY
                .get(ch as usize)
                .copied()
                .unwrap_or([0; 8]);
            for (row, bits) in glyph.iter().enumerate() {
                for col in 0..8 {
                    if bits >> col & 1 == 1 {
                        let (px, py) = at(k as i32, row as i32, col);
                        self.fill(
                            Rect {
                                x: px,
                                y: py,
                                w: scale,
                                h: scale,
                            },
                            c,
                            1.0,
                        );
                    }
                }
            }
        }
    }

    /// Writes the canvas as an 8-bit RGB PNG.
    pub fn save_png(&self, path: &Path) -> Result<(), HarnessError> {
        let png = |source| HarnessError::Png {
            path: path.to_owned(),
            source,
        };
        let f = std::fs::File::create(path).map_err(HarnessError::io("create", path))?;
        let mut enc = png::Encoder::new(std::io::BufWriter::new(f), self.w as u32, self.h as u32);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut w = enc.write_header().map_err(png)?;
        let bytes: Vec<u8> = self.px.iter().flatten().copied().collect();
        w.write_image_data(&bytes).map_err(png)
    }
}

/// Width in pixels of `s` at `scale`.
pub fn text_width(s: &str, scale: i32) -> i32 {
    s.chars().count() as i32 * 8 * scale
}

/// 1-2-5 tick values covering `[lo, hi]` with about `n` ticks.
pub fn ticks(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    let span = (hi - lo).abs().max(1e-12);
    let raw = span / n.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    // Multiples of `step`, rounded to its decimals (3 × 0.2 is 0.6, not 0.6000000000000001).
    let scale = 10f64.powi((-step.log10().floor()).max(0.0) as i32 + 1);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    (first..=last)
        .map(|k| (k as f64 * step * scale).round() / scale)
        .collect()
}

fn fmt_tick(v: f64) -> String {
    if v == 0.0 {
        "0".to_owned()
    } else if v.abs() >= 1000.0 || (v.fract() == 0.0 && v.abs() >= 1.0) {
        format!("{v:.0}")
    } else if (v * 10.0).fract().abs() < 1e-9 {
        format!("{v:.1}")
    } else {
        format!("{v:.2}")
    }
}

/// One curve: mean over seeds with an optional ±std band.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// Colour.
    pub color: Rgb,
    /// x values.
    pub x: Vec<f64>,
    /// Mean.
    pub mean: Vec<f64>,
    /// Standard deviation (band), if any.
    pub std: Option<Vec<f64>>,
}

/// Axes of a chart: maps data to pixels inside `plot`.
#[derive(Clone, Copy, Debug)]
pub struct Axes {
    plot: Rect,
    x: (f64, f64),
    y: (f64, f64),
}

impl Axes {
    /// Pixel of data point `(x, y)`.
    pub fn px(&self, x: f64, y: f64) -> (f32, f32) {
        let fx = (x - self.x.0) / (self.x.1 - self.x.0).max(1e-12);
        let fy = (y - self.y.0) / (self.y.1 - self.y.0).max(1e-12);
        (
            self.plot.x as f32 + fx as f32 * self.plot.w as f32,
            (self.plot.y + self.plot.h) as f32 - fy as f32 * self.plot.h as f32,
        )
    }
}

/// Draws frame, grid, ticks (numeric x ticks unless `categorical`), title and axis labels
/// in `area`; returns the axes.
#[allow(clippy::too_many_arguments)]
pub fn axes(
    c: &mut Canvas,
    area: Rect,
    title: &str,
    xlabel: &str,
    ylabel: &str,
    x: (f64, f64),
    y: (f64, f64),
    categorical: bool,
) -> Axes {
    let plot = Rect {
        x: area.x + 70,
        y: area.y + 30,
        w: area.w - 90,
        h: area.h - 80,
    };
    let ax = Axes { plot, x, y };
    c.text(
        area.x + (area.w - text_width(title, 2)) / 2,
        area.y + 6,
        title,
        BLACK,
        2,
    );
    for t in ticks(y.0, y.1, 5) {
        let (_, py) = ax.px(x.0, t);
        c.line(plot.x as f32, py, (plot.x + plot.w) as f32, py, GREY, 1);
        let s = fmt_tick(t);
        c.text(plot.x - 6 - text_width(&s, 1), py as i32 - 4, &s, BLACK, 1);
    }
    let xt = if categorical {
        Vec::new()
    } else {
        ticks(x.0, x.1, 6)
    };
    for t in xt {
        let (px, _) = ax.px(t, y.0);
        c.line(px, plot.y as f32, px, (plot.y + plot.h) as f32, GREY, 1);
        let s = fmt_tick(t);
        c.text(
            px as i32 - text_width(&s, 1) / 2,
            plot.y + plot.h + 6,
            &s,
            BLACK,
            1,
        );
    }
    let (l, t, r, b) = (
        plot.x as f32,
        plot.y as f32,
        (plot.x + plot.w) as f32,
        (plot.y + plot.h) as f32,
    );
    c.line(l, b, r, b, BLACK, 1);
    c.line(l, t, l, b, BLACK, 1);
    c.text(
        plot.x + (plot.w - text_width(xlabel, 1)) / 2,
        plot.y + plot.h + 22,
        xlabel,
        BLACK,
        1,
    );
    c.text_up(
        area.x + 8,
        plot.y + (plot.h + text_width(ylabel, 1)) / 2,
        ylabel,
        BLACK,
        1,
    );
    ax
}

/// Range of `v` padded by 5 % (never empty).
pub fn range(v: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for x in v.filter(|x| x.is_finite()) {
        lo = lo.min(x);
        hi = hi.max(x);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-9 {
        return (lo - 0.5, hi + 0.5);
    }
    let pad = (hi - lo) * 0.05;
    (lo - pad, hi + pad)
}

/// A line chart of `series` (mean lines over shaded ±std bands) with a legend.
pub fn line_chart(
    c: &mut Canvas,
    area: Rect,
    title: &str,
    xlabel: &str,
    ylabel: &str,
    series: &[Series],
    y_range: Option<(f64, f64)>,
) {
    let xr = range(series.iter().flat_map(|s| s.x.iter().copied()));
    let xr = (xr.0.max(0.0), xr.1);
    let yr = y_range.unwrap_or_else(|| {
        range(series.iter().flat_map(|s| {
            let sd = s.std.clone().unwrap_or_else(|| vec![0.0; s.mean.len()]);
            s.mean
                .iter()
                .zip(sd)
                .flat_map(|(m, d)| [m - d, m + d])
                .collect::<Vec<_>>()
        }))
    });
    let ax = axes(c, area, title, xlabel, ylabel, xr, yr, false);
    let clamp = |v: f64| v.clamp(yr.0, yr.1);
    for s in series {
        if let Some(sd) = &s.std {
            // Band: vertical spans between consecutive points.
            for k in 1..s.x.len() {
                let (xa, _) = ax.px(s.x[k - 1], 0.0);
                let (xb, _) = ax.px(s.x[k], 0.0);
                let cols = (xb - xa).abs().ceil().max(1.0) as i32;
                for j in 0..=cols {
                    let t = f64::from(j) / f64::from(cols);
                    let m = s.mean[k - 1] + (s.mean[k] - s.mean[k - 1]) * t;
                    let d = sd[k - 1] + (sd[k] - sd[k - 1]) * t;
                    let (px, top) = ax.px(s.x[k - 1] + (s.x[k] - s.x[k - 1]) * t, clamp(m + d));
                    let (_, bot) = ax.px(0.0, clamp(m - d));
                    for y in top as i32..=bot as i32 {
                        c.blend(px as i32, y, s.color, 0.18);
                    }
                }
            }
        }
    }
    for s in series {
        for k in 1..s.x.len() {
            let (x0, y0) = ax.px(s.x[k - 1], clamp(s.mean[k - 1]));
            let (x1, y1) = ax.px(s.x[k], clamp(s.mean[k]));
            c.line(x0, y0, x1, y1, s.color, 2);
        }
    }
    legend(c, &ax, series.iter().map(|s| (s.label.as_str(), s.color)));
}

/// A legend box in the top right of the plot.
pub fn legend<'a>(c: &mut Canvas, ax: &Axes, items: impl Iterator<Item = (&'a str, Rgb)>) {
    let items: Vec<_> = items.collect();
    if items.is_empty() {
        return;
    }
    let w = items
        .iter()
        .map(|(l, _)| text_width(l, 1))
        .max()
        .unwrap_or(0)
        + 34;
    let h = items.len() as i32 * 14 + 8;
    let r = Rect {
        x: ax.plot.x + ax.plot.w - w - 6,
        y: ax.plot.y + 6,
        w,
        h,
    };
    c.fill(r, WHITE, 0.85);
    for (k, (label, color)) in items.iter().enumerate() {
        let y = r.y + 6 + k as i32 * 14;
        c.line(
            (r.x + 6) as f32,
            (y + 4) as f32,
            (r.x + 24) as f32,
            (y + 4) as f32,
            *color,
            3,
        );
        c.text(r.x + 30, y, label, BLACK, 1);
    }
}

/// A perceptually ordered colour map (dark blue → yellow) for `t` in [0, 1].
pub fn colormap(t: f32) -> Rgb {
    let stops: [(f32, Rgb); 5] = [
        (0.0, [68, 1, 84]),
        (0.25, [59, 82, 139]),
        (0.5, [33, 145, 140]),
        (0.75, [94, 201, 98]),
        (1.0, [253, 231, 37]),
    ];
    let t = t.clamp(0.0, 1.0);
    for w in stops.windows(2) {
        let ((ta, ca), (tb, cb)) = (w[0], w[1]);
        if t <= tb {
            let f = (t - ta) / (tb - ta);
            return [0, 1, 2]
                .map(|k| (f32::from(ca[k]) + (f32::from(cb[k]) - f32::from(ca[k])) * f) as u8);
        }
    }
    stops[4].1
}

/// A scatter map of `(x, y, value)` coloured by value in `v_range`, equal aspect ratio.
pub fn scatter_map(
    c: &mut Canvas,
    area: Rect,
    title: &str,
    points: &[(f32, f32, f32)],
    v_range: (f32, f32),
) {
    let xr = range(points.iter().map(|p| f64::from(p.0)));
    let yr = range(points.iter().map(|p| f64::from(p.1)));
    // Equal aspect: widen the narrower range.
    let plot_w = f64::from(area.w - 90);
    let plot_h = f64::from(area.h - 80);
    let (sx, sy) = ((xr.1 - xr.0) / plot_w, (yr.1 - yr.0) / plot_h);
    let s = sx.max(sy);
    let (cx, cy) = ((xr.0 + xr.1) / 2.0, (yr.0 + yr.1) / 2.0);
    let xr = (cx - s * plot_w / 2.0, cx + s * plot_w / 2.0);
    let yr = (cy - s * plot_h / 2.0, cy + s * plot_h / 2.0);
    let ax = axes(c, area, title, "x (m)", "y (m)", xr, yr, false);
    for &(x, y, v) in points {
        let t = (v - v_range.0) / (v_range.1 - v_range.0).max(1e-6);
        let (px, py) = ax.px(f64::from(x), f64::from(y));
        c.fill(
            Rect {
                x: px as i32 - 2,
                y: py as i32 - 2,
                w: 5,
                h: 5,
            },
            colormap(t),
            1.0,
        );
    }
}

/// A vertical colour bar for `v_range` labelled `label`.
pub fn colorbar(c: &mut Canvas, area: Rect, label: &str, v_range: (f32, f32)) {
    let bar = Rect {
        x: area.x + 10,
        y: area.y + 30,
        w: 16,
        h: area.h - 80,
    };
    for k in 0..bar.h {
        let t = 1.0 - k as f32 / bar.h as f32;
        c.fill(
            Rect {
                x: bar.x,
                y: bar.y + k,
                w: bar.w,
                h: 1,
            },
            colormap(t),
            1.0,
        );
    }
    for (t, v) in [
        (0.0, v_range.0),
        (0.5, (v_range.0 + v_range.1) / 2.0),
        (1.0, v_range.1),
    ] {
        let y = bar.y + bar.h - (t * bar.h as f32) as i32;
        c.text(bar.x + bar.w + 4, y - 4, &format!("{v:.2}"), BLACK, 1);
    }
    c.text_up(
        bar.x + bar.w + 48,
        bar.y + (bar.h + text_width(label, 1)) / 2,
        label,
        BLACK,
        1,
    );
}

/// One bar series: label, colour, value per category, optional error per category.
pub type BarSeries = (String, Rgb, Vec<f64>, Option<Vec<f64>>);

/// Grouped bars: one group per category, one bar per series, with error bars where given.
#[allow(clippy::too_many_arguments)]
pub fn bars(
    c: &mut Canvas,
    area: Rect,
    title: &str,
    xlabel: &str,
    ylabel: &str,
    categories: &[String],
    series: &[BarSeries],
) {
    let top = series
        .iter()
        .flat_map(|(_, _, v, e)| {
            v.iter()
                .enumerate()
                .map(|(k, x)| x + e.as_ref().map_or(0.0, |e| e[k]))
                .collect::<Vec<_>>()
        })
        .fold(0.0f64, f64::max);
    let n = categories.len().max(1) as f64;
    let ax = axes(
        c,
        area,
        title,
        xlabel,
        ylabel,
        (0.0, n),
        (0.0, (top * 1.1).max(1e-9)),
        true,
    );
    let group_w = ax.plot.w as f64 / n;
    let bar_w = group_w * 0.8 / series.len().max(1) as f64;
    for (k, cat) in categories.iter().enumerate() {
        let gx = ax.plot.x as f64 + k as f64 * group_w + group_w * 0.1;
        for (j, (_, color, v, e)) in series.iter().enumerate() {
            let (_, py) = ax.px(0.0, v[k]);
            let x0 = (gx + j as f64 * bar_w) as i32;
            let base = ax.plot.y + ax.plot.h;
            c.fill(
                Rect {
                    x: x0,
                    y: py as i32,
                    w: bar_w.max(1.0) as i32 - 1,
                    h: base - py as i32,
                },
                *color,
                1.0,
            );
            if let Some(e) = e {
                let (_, hi) = ax.px(0.0, v[k] + e[k]);
                let (_, lo) = ax.px(0.0, (v[k] - e[k]).max(0.0));
                let mx = x0 as f32 + bar_w as f32 / 2.0;
                c.line(mx, hi, mx, lo, BLACK, 1);
            }
        }
        let w = text_width(cat, 1);
        c.text(
            (gx + group_w * 0.4) as i32 - w / 2,
            ax.plot.y + ax.plot.h + 6,
            cat,
            BLACK,
            1,
        );
    }
    legend(
        c,
        &ax,
        series.iter().map(|(l, col, _, _)| (l.as_str(), *col)),
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_and_cover_the_range() {
        assert_eq!(ticks(0.0, 1.0, 5), [0.0, 0.2, 0.4, 0.6, 0.8, 1.0]);
        let t = ticks(3.0, 597.0, 6);
        assert_eq!(t.first().copied(), Some(100.0));
        assert_eq!(t.last().copied(), Some(500.0));
    }

    #[test]
    fn a_chart_draws_its_series_in_their_colours() {
        let mut c = Canvas::new(400, 300);
        let s = Series {
            label: "a".into(),
            color: PALETTE[1],
            x: vec![0.0, 10.0],
            mean: vec![0.0, 1.0],
            std: Some(vec![0.1, 0.1]),
        };
        line_chart(
            &mut c,
            Rect {
                x: 0,
                y: 0,
                w: 400,
                h: 300,
            },
            "t",
            "x",
            "y",
            &[s],
            None,
        );
        let hits = c.px.iter().filter(|p| **p == PALETTE[1]).count();
        assert!(hits > 100, "{hits} pixels of the series colour");
        assert!(c.px.contains(&BLACK), "axes and text");
    }
}
