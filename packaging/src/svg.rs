//! The two figures of `documentation/`, written as SVG text (deterministic: fixed number
//! formats, no time stamps): the reference result ([`plot`]) and the closed loop of the
//! two FMUs ([`closed_loop`]).

use std::fmt::Write as _;

use crate::coupling::{Side, FREE_INPUTS, LINKS};

/// One panel of a plot: a column of the trace, its label and a display scale.
#[derive(Debug, Clone, Copy)]
pub struct Panel {
    pub name: &'static str,
    pub label: &'static str,
    /// Displayed value = factor * value.
    pub factor: f64,
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// A "nice" tick spacing for a span (1, 2 or 5 times a power of ten, about 4 ticks).
fn tick_step(span: f64) -> f64 {
    if span.is_nan() || span <= 0.0 || !span.is_finite() {
        return 1.0;
    }
    let raw = span / 4.0;
    let p = 10f64.powf(raw.log10().floor());
    let m = raw / p;
    let k = if m < 1.5 {
        1.0
    } else if m < 3.5 {
        2.0
    } else if m < 7.5 {
        5.0
    } else {
        10.0
    };
    k * p
}

/// A tick label with as many decimals as the spacing needs.
fn tick_label(x: f64, step: f64) -> String {
    let decimals = (-step.log10().floor()).max(0.0) as usize;
    let s = format!("{x:.decimals$}");
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        "0".into()
    } else {
        s
    }
}

/// Stacked time plots of `panels` (each a series of `time`), `title` on top. `series`
/// returns a panel's values; a panel whose column is missing is skipped.
pub fn plot<'a>(
    title: &str,
    time: &[f64],
    panels: &[Panel],
    series: impl Fn(&str) -> Option<&'a [f64]>,
) -> String {
    let (w, ph, left, right, top, gap) = (720.0, 120.0, 70.0, 20.0, 40.0, 30.0);
    let shown: Vec<(&Panel, &[f64])> = panels
        .iter()
        .filter_map(|p| series(p.name).map(|v| (p, v)))
        .collect();
    let h = top + shown.len() as f64 * (ph + gap) + 20.0;
    let (t0, t1) = (
        time.first().copied().unwrap_or(0.0),
        time.last().copied().unwrap_or(1.0),
    );
    let tspan = if t1 > t0 { t1 - t0 } else { 1.0 };
    let pw = w - left - right;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w:.0}\" height=\"{h:.0}\" \
viewBox=\"0 0 {w:.0} {h:.0}\" font-family=\"sans-serif\" font-size=\"11\">\n\
<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n\
<text x=\"{:.1}\" y=\"20\" text-anchor=\"middle\" font-size=\"14\">{}</text>",
        w / 2.0,
        esc(title)
    );
    for (i, (p, v)) in shown.iter().enumerate() {
        let y0 = top + i as f64 * (ph + gap);
        let vals: Vec<f64> = v.iter().map(|x| x * p.factor).collect();
        let (mut lo, mut hi) = vals
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            });
        if !lo.is_finite() || !hi.is_finite() {
            (lo, hi) = (-1.0, 1.0);
        }
        if hi - lo < 1e-12 {
            (lo, hi) = (lo - 1.0, hi + 1.0);
        }
        let step = tick_step(hi - lo);
        let (lo, hi) = ((lo / step).floor() * step, (hi / step).ceil() * step);
        let sx = |t: f64| left + (t - t0) / tspan * pw;
        let sy = |x: f64| y0 + ph - (x - lo) / (hi - lo) * ph;
        let _ = writeln!(
            s,
            "<rect x=\"{left:.1}\" y=\"{y0:.1}\" width=\"{pw:.1}\" height=\"{ph:.1}\" fill=\"none\" stroke=\"#888\"/>\n\
<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"12\">{}</text>",
            left + 4.0,
            y0 - 6.0,
            esc(p.label)
        );
        let mut y = lo;
        while y <= hi + step * 1e-9 {
            let yy = sy(y);
            let _ = writeln!(
                s,
                "<line x1=\"{left:.1}\" y1=\"{yy:.1}\" x2=\"{:.1}\" y2=\"{yy:.1}\" stroke=\"#ddd\"/>\
<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"end\">{}</text>",
                left + pw,
                left - 4.0,
                yy + 4.0,
                tick_label(y, step)
            );
            y += step;
        }
        let tstep = tick_step(tspan);
        let mut t = (t0 / tstep).ceil() * tstep;
        while t <= t1 + tstep * 1e-9 {
            let xx = sx(t);
            let _ = writeln!(
                s,
                "<line x1=\"{xx:.1}\" y1=\"{:.1}\" x2=\"{xx:.1}\" y2=\"{:.1}\" stroke=\"#888\"/>\
<text x=\"{xx:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{}</text>",
                y0 + ph,
                y0 + ph + 4.0,
                y0 + ph + 15.0,
                tick_label(t, tstep)
            );
            t += tstep;
        }
        let mut pts = String::new();
        for (t, x) in time.iter().zip(&vals) {
            let _ = write!(pts, "{:.1},{:.1} ", sx(*t), sy(*x));
        }
        let _ = writeln!(
            s,
            "<polyline fill=\"none\" stroke=\"#1f5fbf\" stroke-width=\"1.3\" points=\"{}\"/>",
            pts.trim_end()
        );
    }
    let _ = writeln!(
        s,
        "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\">time [s]</text>\n</svg>",
        left + pw / 2.0,
        h - 4.0
    );
    s
}

/// The closed loop: the two FMUs as blocks, the connections of [`LINKS`] as two labelled
/// arrows (measurements to the controller, commands to the truck) and the free inputs.
pub fn closed_loop(step: f64) -> String {
    let names = |side: Side| -> Vec<String> {
        LINKS
            .iter()
            .filter(|l| l.from == side)
            .map(|l| format!("{} \u{2192} {}", l.from_var, l.to_var))
            .collect()
    };
    let up = names(Side::Plant);
    let down = names(Side::Controller);
    let line_h = 14.0;
    let (w, bw, bh) = (760.0, 220.0, 70.0);
    let (xl, xr) = (40.0, w - 40.0 - bw);
    let top_rows = up.len() as f64 * line_h;
    let y_ctrl = 40.0;
    let y_plant = y_ctrl + bh + top_rows.max(down.len() as f64 * line_h) + 60.0;
    let h = y_plant + bh + 70.0;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w:.0}\" height=\"{h:.0}\" \
viewBox=\"0 0 {w:.0} {h:.0}\" font-family=\"sans-serif\" font-size=\"11\">\n\
<defs><marker id=\"a\" viewBox=\"0 0 10 10\" refX=\"10\" refY=\"5\" markerWidth=\"8\" markerHeight=\"8\" \
orient=\"auto\"><path d=\"M0,0 L10,5 L0,10 z\" fill=\"#333\"/></marker></defs>\n\
<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n\
<text x=\"{:.1}\" y=\"20\" text-anchor=\"middle\" font-size=\"14\">Closed loop, communication step {step} s</text>",
        w / 2.0
    );
    let block = |s: &mut String, x: f64, y: f64, title: &str, sub: &str| {
        let _ = writeln!(
            s,
            "<rect x=\"{x:.1}\" y=\"{y:.1}\" width=\"{bw:.1}\" height=\"{bh:.1}\" rx=\"6\" fill=\"#eef3fb\" stroke=\"#1f5fbf\"/>\n\
<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\" font-size=\"14\" font-weight=\"bold\">{}</text>\n\
<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{}</text>",
            x + bw / 2.0,
            y + 30.0,
            esc(title),
            x + bw / 2.0,
            y + 50.0,
            esc(sub)
        );
    };
    // Controller on top (centre), truck below.
    let xc = (w - bw) / 2.0;
    block(
        &mut s,
        xc,
        y_ctrl,
        "RolloverController",
        "observer + MPC / LQC",
    );
    block(
        &mut s,
        xc,
        y_plant,
        "TruckPlant",
        "truck, tyres, wind, road",
    );
    // Measurements: from the truck's left side up into the controller's left side.
    let x_up = xl + 30.0;
    let _ = writeln!(
        s,
        "<polyline fill=\"none\" stroke=\"#333\" stroke-width=\"1.5\" marker-end=\"url(#a)\" \
points=\"{xc:.1},{:.1} {x_up:.1},{:.1} {x_up:.1},{:.1} {xc:.1},{:.1}\"/>",
        y_plant + bh / 2.0,
        y_plant + bh / 2.0,
        y_ctrl + bh / 2.0,
        y_ctrl + bh / 2.0
    );
    let _ = writeln!(
        s,
        "<text x=\"{:.1}\" y=\"{:.1}\" font-weight=\"bold\">measurements (truck outputs \u{2192} controller inputs)</text>",
        x_up + 6.0,
        y_ctrl + bh + 16.0
    );
    for (i, t) in up.iter().enumerate() {
        let _ = writeln!(
            s,
            "<text x=\"{:.1}\" y=\"{:.1}\">{}</text>",
            x_up + 6.0,
            y_ctrl + bh + 30.0 + i as f64 * line_h,
            esc(t)
        );
    }
    // Commands: from the controller's right side down into the truck's right side.
    let x_down = xr + bw - 30.0;
    let _ = writeln!(
        s,
        "<polyline fill=\"none\" stroke=\"#333\" stroke-width=\"1.5\" marker-end=\"url(#a)\" \
points=\"{:.1},{:.1} {x_down:.1},{:.1} {x_down:.1},{:.1} {:.1},{:.1}\"/>",
        xc + bw,
        y_ctrl + bh / 2.0,
        y_ctrl + bh / 2.0,
        y_plant + bh / 2.0,
        xc + bw,
        y_plant + bh / 2.0
    );
    let _ = writeln!(
        s,
        "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"end\" font-weight=\"bold\">commands (controller outputs \u{2192} truck inputs)</text>",
        x_down - 6.0,
        y_ctrl + bh + 16.0
    );
    for (i, t) in down.iter().enumerate() {
        let _ = writeln!(
            s,
            "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"end\">{}</text>",
            x_down - 6.0,
            y_ctrl + bh + 30.0 + i as f64 * line_h,
            esc(t)
        );
    }
    // Free inputs below the truck / above the controller.
    let free = |side: Side| -> Vec<&str> {
        FREE_INPUTS
            .iter()
            .filter(|(s, _, _)| *s == side)
            .map(|(_, n, _)| *n)
            .collect()
    };
    let _ = writeln!(
        s,
        "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\">disturbance inputs: {}</text>",
        xc + bw / 2.0,
        y_plant + bh + 36.0,
        esc(&free(Side::Plant).join(", "))
    );
    let _ = writeln!(
        s,
        "<line x1=\"{:.1}\" y1=\"{:.1}\" x2=\"{:.1}\" y2=\"{:.1}\" stroke=\"#333\" marker-end=\"url(#a)\"/>",
        xc + bw / 2.0,
        y_plant + bh + 24.0,
        xc + bw / 2.0,
        y_plant + bh
    );
    let _ = writeln!(
        s,
        "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"start\">{} (reference)</text>\n</svg>",
        xc + bw + 8.0,
        y_ctrl + 14.0,
        esc(&free(Side::Controller).join(", "))
    );
    s
}
