//! Plain SVG for the report: the three panels of Figures 7/8 and the line plot of Figure 3.

use std::fmt::Write;

const PANEL: f64 = 240.0;
const MARGIN: f64 = 14.0;

/// Maps object coordinates (metres, y up) into a panel (pixels, y down).
struct Frame {
    min: [f64; 2],
    scale: f64,
    offset: [f64; 2],
}

impl Frame {
    fn fit(points: &[[f64; 2]]) -> Self {
        let mut min = [f64::INFINITY; 2];
        let mut max = [f64::NEG_INFINITY; 2];
        for p in points {
            for k in 0..2 {
                min[k] = min[k].min(p[k]);
                max[k] = max[k].max(p[k]);
            }
        }
        let extent = (max[0] - min[0]).max(max[1] - min[1]).max(1e-9);
        let scale = (PANEL - 2.0 * MARGIN) / extent;
        let offset = [
            MARGIN + 0.5 * ((PANEL - 2.0 * MARGIN) - (max[0] - min[0]) * scale),
            MARGIN + 0.5 * ((PANEL - 2.0 * MARGIN) - (max[1] - min[1]) * scale),
        ];
        Self { min, scale, offset }
    }

    fn map(&self, p: [f64; 2], panel: usize) -> (f64, f64) {
        let x = self.offset[0] + (p[0] - self.min[0]) * self.scale + panel as f64 * PANEL;
        let y = PANEL - (self.offset[1] + (p[1] - self.min[1]) * self.scale) + 20.0;
        (x, y)
    }
}

fn polygon(out: &mut String, frame: &Frame, contour: &[[f64; 2]], panel: usize, style: &str) {
    let pts: Vec<String> = contour
        .iter()
        .map(|&p| {
            let (x, y) = frame.map(p, panel);
            format!("{x:.1},{y:.1}")
        })
        .collect();
    let _ = writeln!(out, r#"<polygon points="{}" {style}/>"#, pts.join(" "));
}

fn dots(out: &mut String, frame: &Frame, pts: &[[f64; 2]], panel: usize, r: f64, fill: &str) {
    for &p in pts {
        let (x, y) = frame.map(p, panel);
        let _ = writeln!(
            out,
            r#"<circle cx="{x:.1}" cy="{y:.1}" r="{r}" fill="{fill}"/>"#
        );
    }
}

fn segment(out: &mut String, frame: &Frame, a: [f64; 2], b: [f64; 2], panel: usize, style: &str) {
    let (x1, y1) = frame.map(a, panel);
    let (x2, y2) = frame.map(b, panel);
    let _ = writeln!(
        out,
        r#"<line x1="{x1:.1}" y1="{y1:.1}" x2="{x2:.1}" y2="{y2:.1}" {style}/>"#
    );
}

/// Three panels side by side: the valid points (step 1), the admitted sets (step 3's tree),
/// the chosen grasp; the handle region, if any, drawn thick in every panel.
pub fn three_panels(
    name: &str,
    contour: &[[f64; 2]],
    handle: &[[f64; 2]],
    valid: &[[f64; 2]],
    admitted: &[[[f64; 2]; 2]],
    chosen: &[[f64; 2]],
) -> String {
    let frame = Frame::fit(contour);
    let mut out = String::new();
    let _ = writeln!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif" font-size="12">"#,
        w = 3.0 * PANEL,
        h = PANEL + 28.0
    );
    let _ = writeln!(out, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let titles = [
        format!("{name}: {} valid points", valid.len()),
        format!("{} admitted sets", admitted.len()),
        if chosen.is_empty() {
            "no grasp".to_string()
        } else {
            "chosen grasp".to_string()
        },
    ];
    for (panel, title) in titles.iter().enumerate() {
        let _ = writeln!(
            out,
            r#"<text x="{:.1}" y="14">{}</text>"#,
            panel as f64 * PANEL + 6.0,
            escape(title)
        );
        polygon(
            &mut out,
            &frame,
            contour,
            panel,
            r##"fill="#f2f2f2" stroke="#555" stroke-width="1""##,
        );
        dots(&mut out, &frame, handle, panel, 2.2, "#f0c36d");
    }
    dots(&mut out, &frame, valid, 0, 1.8, "#1f77b4");
    // Many sets: draw at most 400, faintly.
    let step = admitted.len().div_ceil(400).max(1);
    for set in admitted.iter().step_by(step) {
        segment(
            &mut out,
            &frame,
            set[0],
            set[1],
            1,
            r##"stroke="#2ca02c" stroke-opacity="0.25" stroke-width="0.8""##,
        );
    }
    if chosen.len() == 2 {
        segment(
            &mut out,
            &frame,
            chosen[0],
            chosen[1],
            2,
            r##"stroke="#d62728" stroke-width="2""##,
        );
    }
    dots(&mut out, &frame, chosen, 2, 4.0, "#d62728");
    out.push_str("</svg>\n");
    out
}

/// A line plot: one line per series over shared x values, y in [y_min, 1].
pub fn line_plot(title: &str, x: &[usize], series: &[(String, Vec<f64>)], y_min: f64) -> String {
    let (w, h) = (640.0, 400.0);
    let (left, right, top, bottom) = (56.0, 150.0, 30.0, 44.0);
    let x_max = x.iter().copied().max().unwrap_or(1).max(1) as f64;
    let x_min = x.iter().copied().min().unwrap_or(0) as f64;
    let px = |v: f64| left + (v - x_min) / (x_max - x_min).max(1.0) * (w - left - right);
    let py = |v: f64| top + (1.0 - (v - y_min) / (1.0 - y_min).max(1e-9)) * (h - top - bottom);
    let colours = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e"];
    let mut out = String::new();
    let _ = writeln!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif" font-size="12">"#
    );
    let _ = writeln!(out, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let _ = writeln!(out, r#"<text x="{left}" y="18">{}</text>"#, escape(title));
    // Axes and grid: lines every 5 % (every 10 % over a wide range).
    let step = if 1.0 - y_min > 0.3 { 0.1 } else { 0.05 };
    let mut y = (y_min / step).ceil() * step;
    while y <= 1.0 + 1e-9 {
        let yy = py(y);
        let _ = writeln!(
            out,
            r##"<line x1="{left}" y1="{yy:.1}" x2="{:.1}" y2="{yy:.1}" stroke="#ddd"/><text x="{:.1}" y="{:.1}" text-anchor="end">{:.0} %</text>"##,
            w - right,
            left - 6.0,
            yy + 4.0,
            y * 100.0
        );
        y += step;
    }
    // At most ten x labels.
    let every = x.len().div_ceil(10).max(1);
    for &v in x.iter().step_by(every) {
        let xx = px(v as f64);
        let _ = writeln!(
            out,
            r#"<text x="{xx:.1}" y="{:.1}" text-anchor="middle">{v}</text>"#,
            h - bottom + 16.0
        );
    }
    let _ = writeln!(
        out,
        r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">training examples</text>"#,
        left + 0.5 * (w - left - right),
        h - 8.0
    );
    for (k, (name, ys)) in series.iter().enumerate() {
        let c = colours[k % colours.len()];
        let pts: Vec<String> = x
            .iter()
            .zip(ys)
            .map(|(&xv, &yv)| format!("{:.1},{:.1}", px(xv as f64), py(yv.max(y_min))))
            .collect();
        let _ = writeln!(
            out,
            r#"<polyline points="{}" fill="none" stroke="{c}" stroke-width="2"/>"#,
            pts.join(" ")
        );
        let ly = top + 20.0 * k as f64 + 10.0;
        let _ = writeln!(
            out,
            r#"<line x1="{:.1}" y1="{ly:.1}" x2="{:.1}" y2="{ly:.1}" stroke="{c}" stroke-width="2"/><text x="{:.1}" y="{:.1}">{}</text>"#,
            w - right + 12.0,
            w - right + 36.0,
            w - right + 42.0,
            ly + 4.0,
            escape(name)
        );
    }
    out.push_str("</svg>\n");
    out
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}
