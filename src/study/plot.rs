//! Error-against-cost charts as PNG: log-log axes, one line per knob, the Pareto front marked,
//! labels in the built-in bitmap font ([`super::font`]). Drawn by hand and encoded with the
//! `png` crate, so no font or graphics stack is needed.

use super::font;

/// An RGB colour.
pub type Rgb = [u8; 3];

const WHITE: Rgb = [255, 255, 255];
const BLACK: Rgb = [0, 0, 0];
const GRID: Rgb = [225, 225, 225];
const FRONT: Rgb = [120, 120, 120];

/// Line colours, one per knob (colour-blind safe, after Okabe & Ito).
pub const PALETTE: [Rgb; 7] = [
    [0, 114, 178],
    [213, 94, 0],
    [0, 158, 115],
    [204, 121, 167],
    [230, 159, 0],
    [86, 180, 233],
    [140, 90, 40],
];

/// An RGB raster.
#[derive(Clone, Debug)]
pub struct Canvas {
    pub width: usize,
    pub height: usize,
    pub pixels: Vec<Rgb>,
}

impl Canvas {
    pub fn new(width: usize, height: usize) -> Self {
        Self {
            width,
            height,
            pixels: vec![WHITE; width * height],
        }
    }

    fn set(&mut self, x: i64, y: i64, c: Rgb) {
        if x >= 0 && y >= 0 && (x as usize) < self.width && (y as usize) < self.height {
            self.pixels[y as usize * self.width + x as usize] = c;
        }
    }

    /// A filled square of side `2r + 1` centred on `(x, y)`.
    fn dot(&mut self, x: i64, y: i64, r: i64, c: Rgb) {
        for dy in -r..=r {
            for dx in -r..=r {
                self.set(x + dx, y + dy, c);
            }
        }
    }

    /// A line `thickness` pixels wide; with `dash > 0`, drawn `dash` pixels on, `dash` off.
    fn line(&mut self, a: (f64, f64), b: (f64, f64), thickness: i64, dash: usize, c: Rgb) {
        let n = ((b.0 - a.0).abs().max((b.1 - a.1).abs()).ceil() as usize).max(1);
        let r = (thickness - 1) / 2;
        for k in 0..=n {
            if dash > 0 && (k / dash) % 2 == 1 {
                continue;
            }
            let t = k as f64 / n as f64;
            let x = a.0 + t * (b.0 - a.0);
            let y = a.1 + t * (b.1 - a.1);
            self.dot(x.round() as i64, y.round() as i64, r, c);
        }
    }

    /// A ring of radius `r` (pixels), 2 pixels wide.
    fn ring(&mut self, x: f64, y: f64, r: f64, c: Rgb) {
        let n = (8.0 * r).ceil() as usize;
        for k in 0..n {
            let phi = k as f64 / n as f64 * std::f64::consts::TAU;
            for rr in [r, r + 1.0] {
                self.set(
                    (x + rr * phi.cos()).round() as i64,
                    (y + rr * phi.sin()).round() as i64,
                    c,
                );
            }
        }
    }

    /// Text with its top-left corner at `(x, y)`, each font pixel `scale` pixels wide; with
    /// `vertical`, rotated a quarter turn anticlockwise (reading upwards from `(x, y)`, which
    /// is then the bottom-left corner).
    pub fn text(&mut self, x: i64, y: i64, s: &str, scale: usize, vertical: bool, c: Rgb) {
        for (k, ch) in s.chars().enumerate() {
            let g = font::glyph(ch);
            for (row, bits) in g.iter().enumerate() {
                for col in 0..font::WIDTH {
                    if bits & (1 << (font::WIDTH - 1 - col)) == 0 {
                        continue;
                    }
                    let u = (k * font::ADVANCE + col) * scale;
                    let v = row * scale;
                    for sy in 0..scale {
                        for sx in 0..scale {
                            let (du, dv) = ((u + sx) as i64, (v + sy) as i64);
                            if vertical {
                                self.set(x + dv, y - du, c);
                            } else {
                                self.set(x + du, y + dv, c);
                            }
                        }
                    }
                }
            }
        }
    }

    /// Width of `s` in pixels at `scale`.
    pub fn text_width(s: &str, scale: usize) -> i64 {
        (s.chars().count() * font::ADVANCE * scale) as i64
    }

    /// PNG bytes (8-bit RGB).
    pub fn to_png(&self) -> anyhow::Result<Vec<u8>> {
        let mut out = Vec::new();
        {
            let mut enc = png::Encoder::new(&mut out, self.width as u32, self.height as u32);
            enc.set_color(png::ColorType::Rgb);
            enc.set_depth(png::BitDepth::Eight);
            let mut w = enc.write_header()?;
            let data: Vec<u8> = self.pixels.iter().flatten().copied().collect();
            w.write_image_data(&data)?;
        }
        Ok(out)
    }
}

/// One line of a chart: a knob's runs in sweep order.
#[derive(Clone, Debug)]
pub struct Line {
    pub label: String,
    /// `(cost, error)`; points that are not finite and positive are left out.
    pub points: Vec<(f64, f64)>,
}

/// An error-against-cost chart.
#[derive(Clone, Debug)]
pub struct Chart {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub lines: Vec<Line>,
}

fn plottable(p: &(f64, f64)) -> bool {
    p.0.is_finite() && p.1.is_finite() && p.0 > 0.0 && p.1 > 0.0
}

/// The non-dominated points of `points` (none cheaper with a smaller or equal error), by
/// ascending cost.
pub fn pareto_front(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut sorted: Vec<(f64, f64)> = points
        .iter()
        .copied()
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .collect();
    sorted.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    let mut front: Vec<(f64, f64)> = Vec::new();
    for p in sorted {
        if front.last().is_none_or(|l| p.1 < l.1) {
            front.push(p);
        }
    }
    front
}

/// A number as a short axis label: plain decimals from 0.001 to 9999, else `1E-5`.
pub fn tick_label(v: f64) -> String {
    let a = v.abs();
    if (1e-3..1e4).contains(&a) {
        let s = format!("{v:.3}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_string()
    } else {
        let e = v.log10().floor();
        let m = v / 10f64.powf(e);
        if (m - 1.0).abs() < 1e-9 {
            format!("1E{e}")
        } else {
            format!("{}E{e}", tick_label(m))
        }
    }
}

/// Tick values on a log axis spanning `[lo, hi]`: decades, and 2 and 5 between them when the
/// span is short.
fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let decades = (hi / lo).log10();
    let mults: &[f64] = if decades < 0.6 {
        &[1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]
    } else if decades < 1.2 {
        &[1.0, 2.0, 3.0, 5.0]
    } else if decades < 2.5 {
        &[1.0, 3.0]
    } else {
        &[1.0]
    };
    let mut out = Vec::new();
    let mut e = lo.log10().floor() as i32;
    while 10f64.powi(e) <= hi {
        for m in mults {
            let v = m * 10f64.powi(e);
            if v >= lo && v <= hi {
                out.push(v);
            }
        }
        e += 1;
    }
    out
}

/// Range `[lo, hi]` of positive values, widened to a margin on a log scale (at least a factor
/// 2 wide).
fn log_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    for v in values {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !(lo.is_finite() && hi > 0.0) {
        return (0.1, 10.0);
    }
    let pad = ((hi / lo).powf(0.06)).max(1.15);
    let (mut lo, mut hi) = (lo / pad, hi * pad);
    if hi / lo < 2.0 {
        let mid = (lo * hi).sqrt();
        lo = mid / 2f64.sqrt();
        hi = mid * 2f64.sqrt();
    }
    (lo, hi)
}

/// Draw `chart` on a `width × height` canvas.
pub fn render(chart: &Chart, width: usize, height: usize) -> Canvas {
    let mut c = Canvas::new(width, height);
    let all: Vec<(f64, f64)> = chart
        .lines
        .iter()
        .flat_map(|l| l.points.iter().copied())
        .filter(plottable)
        .collect();
    let (x0, x1) = log_range(all.iter().map(|p| p.0));
    let (y0, y1) = log_range(all.iter().map(|p| p.1));
    let (left, right, top, bottom) = (96i64, width as i64 - 24, 44i64, height as i64 - 64);
    let px = |x: f64| left as f64 + (x / x0).log10() / (x1 / x0).log10() * (right - left) as f64;
    let py = |y: f64| bottom as f64 - (y / y0).log10() / (y1 / y0).log10() * (bottom - top) as f64;

    c.text(left, 12, &chart.title, 2, false, BLACK);
    for t in log_ticks(x0, x1) {
        let x = px(t);
        c.line((x, top as f64), (x, bottom as f64), 1, 0, GRID);
        c.line((x, bottom as f64), (x, bottom as f64 + 5.0), 1, 0, BLACK);
        let s = tick_label(t);
        c.text(
            x as i64 - Canvas::text_width(&s, 1) / 2,
            bottom + 9,
            &s,
            1,
            false,
            BLACK,
        );
    }
    for t in log_ticks(y0, y1) {
        let y = py(t);
        c.line((left as f64, y), (right as f64, y), 1, 0, GRID);
        c.line((left as f64 - 5.0, y), (left as f64, y), 1, 0, BLACK);
        let s = tick_label(t);
        c.text(
            left - 9 - Canvas::text_width(&s, 1),
            y as i64 - 3,
            &s,
            1,
            false,
            BLACK,
        );
    }
    let frame = [
        (left, top, right, top),
        (right, top, right, bottom),
        (right, bottom, left, bottom),
        (left, bottom, left, top),
    ];
    for (a, b, cc, d) in frame {
        c.line((a as f64, b as f64), (cc as f64, d as f64), 1, 0, BLACK);
    }
    let xl = Canvas::text_width(&chart.x_label, 2);
    c.text(
        (left + right) / 2 - xl / 2,
        bottom + 28,
        &chart.x_label,
        2,
        false,
        BLACK,
    );
    let yl = Canvas::text_width(&chart.y_label, 2);
    c.text(
        8,
        (top + bottom) / 2 + yl / 2,
        &chart.y_label,
        2,
        true,
        BLACK,
    );

    let front = pareto_front(&all);
    for w in front.windows(2) {
        c.line(
            (px(w[0].0), py(w[0].1)),
            (px(w[1].0), py(w[1].1)),
            3,
            6,
            FRONT,
        );
    }
    for p in &front {
        c.ring(px(p.0), py(p.1), 8.0, FRONT);
    }
    for (k, l) in chart.lines.iter().enumerate() {
        let col = PALETTE[k % PALETTE.len()];
        let pts: Vec<(f64, f64)> = l.points.iter().copied().filter(plottable).collect();
        for w in pts.windows(2) {
            c.line(
                (px(w[0].0), py(w[0].1)),
                (px(w[1].0), py(w[1].1)),
                2,
                0,
                col,
            );
        }
        for p in &pts {
            c.dot(px(p.0).round() as i64, py(p.1).round() as i64, 3, col);
        }
    }
    // Legend, top right inside the frame.
    let mut entries: Vec<(String, Rgb, bool)> = chart
        .lines
        .iter()
        .enumerate()
        .map(|(k, l)| (l.label.clone(), PALETTE[k % PALETTE.len()], false))
        .collect();
    entries.push(("pareto front".into(), FRONT, true));
    let wmax = entries
        .iter()
        .map(|e| Canvas::text_width(&e.0, 1))
        .max()
        .unwrap_or(0);
    let lx = right - wmax - 44;
    for (k, (label, col, dashed)) in entries.iter().enumerate() {
        let y = top + 10 + 14 * k as i64;
        let yy = y as f64 + 3.0;
        c.line(
            (lx as f64, yy),
            (lx as f64 + 24.0, yy),
            if *dashed { 3 } else { 2 },
            if *dashed { 4 } else { 0 },
            *col,
        );
        c.text(lx + 32, y, label, 1, false, BLACK);
    }
    c
}
