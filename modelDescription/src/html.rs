//! `documentation/index.html`: a self-contained page describing the FMU (model data,
//! default experiment, units, and one table per causality listing every variable).

use std::fmt::Write;

use crate::guid::guid;
use crate::number;
use crate::table::{Causality, ModelDescription, VarType, Variable};

/// Escape text for HTML element content and attribute values.
pub(crate) fn esc(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

fn real_text(x: Option<f64>) -> String {
    x.map(|x| number::real(x).unwrap_or_else(|| x.to_string()))
        .unwrap_or_default()
}

/// A display-unit value rounded to 6 decimals (e.g. 30 for pi/6 rad in deg).
fn display_number(x: f64) -> String {
    let r = (x * 1e6).round() / 1e6;
    if r == 0.0 || !r.is_finite() {
        // -0 shows as 0; a value too large to scale shows unrounded.
        return if r == 0.0 { "0".into() } else { x.to_string() };
    }
    r.to_string()
}

/// A Real value in SI, followed by its value in the display unit if there is one.
fn real_cell(md: &ModelDescription, v: &Variable, x: Option<f64>) -> String {
    let si = esc(&real_text(x));
    if let (
        Some(x),
        VarType::Real {
            unit: Some(u),
            display_unit: Some(du),
            ..
        },
    ) = (x, &v.var_type)
    {
        let d = md
            .units
            .iter()
            .find(|unit| unit.name == *u)
            .and_then(|unit| unit.display_units.iter().find(|d| d.name == *du));
        if let Some(d) = d {
            let shown = d.factor * x + d.offset;
            return format!(
                "{si} <span class=\"du\">({} {})</span>",
                esc(&display_number(shown)),
                esc(du)
            );
        }
    }
    si
}

fn cells(md: &ModelDescription, v: &Variable) -> [String; 5] {
    match &v.var_type {
        VarType::Real {
            start,
            min,
            max,
            unit,
            display_unit,
        } => [
            "Real".into(),
            match (unit, display_unit) {
                (Some(u), Some(du)) => format!("{} (shown in {})", esc(u), esc(du)),
                (Some(u), None) => esc(u),
                _ => String::new(),
            },
            real_cell(md, v, *start),
            real_cell(md, v, *min),
            real_cell(md, v, *max),
        ],
        VarType::Integer { start, min, max } => {
            let f = |x: &Option<i32>| x.map(|x| x.to_string()).unwrap_or_default();
            ["Integer".into(), String::new(), f(start), f(min), f(max)]
        }
        VarType::Boolean { start } => [
            "Boolean".into(),
            String::new(),
            start.map(|b| b.to_string()).unwrap_or_default(),
            String::new(),
            String::new(),
        ],
    }
}

const SECTIONS: [(Causality, &str); 6] = [
    (Causality::Input, "Inputs"),
    (Causality::Output, "Outputs"),
    (Causality::Parameter, "Parameters"),
    (Causality::CalculatedParameter, "Calculated parameters"),
    (Causality::Local, "Local variables"),
    (Causality::Independent, "Independent variable"),
];

/// A section the caller adds to the documentation page: a heading and its HTML body
/// (trusted markup, inserted as is).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Section {
    /// The `id` of the heading (an anchor for links).
    pub id: String,
    pub title: String,
    pub html: String,
}

/// The HTML documentation page of `md`.
pub fn to_html(md: &ModelDescription) -> String {
    to_html_with(md, None, &[])
}

/// The page of `md` with its `generationDateAndTime` (if any) in the model table and
/// `sections` after it, before the variable tables.
pub fn to_html_with(md: &ModelDescription, date: Option<&str>, sections: &[Section]) -> String {
    let mut h = String::new();
    let title = esc(md.model_name);
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{title}</title>\n\
<style>body{{font-family:sans-serif;margin:2em}}table{{border-collapse:collapse;margin-bottom:2em}}\
td,th{{border:1px solid #bbb;padding:2px 6px;text-align:left;vertical-align:top}}th{{background:#eee}}\
.du{{color:#666}}code{{background:#f4f4f4}}</style>\n</head>\n<body>\n<h1>{title}</h1>\n<p>{}</p>\n"
    ,
        esc(md.description)
    );
    let de = &md.default_experiment;
    let _ = writeln!(
        h,
        "<table>\n<tr><th>FMI version</th><td>2.0 (Co-Simulation)</td></tr>\n\
<tr><th>modelIdentifier</th><td><code>{}</code></td></tr>\n<tr><th>GUID</th><td><code>{}</code></td></tr>\n\
<tr><th>Version</th><td>{}</td></tr>\n<tr><th>Author</th><td>{}</td></tr>\n{}<tr><th>Generated by</th><td>{}</td></tr>\n\
{}<tr><th>Default experiment</th><td>{} s to {} s, communication step {} s</td></tr>\n</table>",
        esc(md.model_identifier),
        esc(&guid(md)),
        esc(md.version),
        esc(md.author),
        [("Copyright", md.copyright), ("License", md.license)]
            .iter()
            .filter(|(_, v)| !v.is_empty())
            .map(|(k, v)| format!("<tr><th>{k}</th><td>{}</td></tr>\n", esc(v)))
            .collect::<String>(),
        esc(md.generation_tool),
        date.map(|d| format!("<tr><th>Generated on</th><td>{}</td></tr>\n", esc(d)))
            .unwrap_or_default(),
        esc(&real_text(Some(de.start_time))),
        esc(&real_text(Some(de.stop_time))),
        esc(&real_text(Some(de.step_size))),
    );
    for s in sections {
        let _ = writeln!(
            h,
            "<h2 id=\"{}\">{}</h2>\n{}",
            esc(&s.id),
            esc(&s.title),
            s.html
        );
    }
    for (causality, heading) in SECTIONS {
        let vars: Vec<&Variable> = md
            .variables
            .iter()
            .filter(|v| v.causality == causality)
            .collect();
        if vars.is_empty() {
            continue;
        }
        let _ = writeln!(
            h,
            "<h2>{heading} ({})</h2>\n<table>\n<tr><th>Name</th><th>Causality</th><th>Variability</th>\
<th>Type</th><th>Unit</th><th>Start</th><th>Min</th><th>Max</th><th>Description</th></tr>",
            vars.len()
        );
        for v in vars {
            let [ty, unit, start, min, max] = cells(md, v);
            let _ = writeln!(
                h,
                "<tr><td><code>{}</code></td><td>{}</td><td>{}</td><td>{ty}</td><td>{unit}</td>\
<td>{start}</td><td>{min}</td><td>{max}</td><td>{}</td></tr>",
                esc(v.name),
                v.causality.as_str(),
                v.variability.as_str(),
                esc(v.description)
            );
        }
        h.push_str("</table>\n");
    }
    if !md.units.is_empty() {
        h.push_str("<h2>Units</h2>\n<table>\n<tr><th>Unit</th><th>SI base units</th><th>Display units</th></tr>\n");
        for u in &md.units {
            let base: Vec<String> = [
                ("kg", u.kg),
                ("m", u.m),
                ("s", u.s),
                ("A", u.a),
                ("K", u.k),
                ("mol", u.mol),
                ("cd", u.cd),
                ("rad", u.rad),
            ]
            .iter()
            .filter(|(_, e)| *e != 0)
            .map(|(n, e)| {
                if *e == 1 {
                    n.to_string()
                } else {
                    format!("{n}<sup>{e}</sup>")
                }
            })
            .collect();
            let disp: Vec<String> = u
                .display_units
                .iter()
                .map(|d| {
                    format!(
                        "{} = {} &times; {} + {}",
                        esc(d.name),
                        esc(&real_text(Some(d.factor))),
                        esc(u.name),
                        esc(&real_text(Some(d.offset)))
                    )
                })
                .collect();
            let _ = writeln!(
                h,
                "<tr><td>{}</td><td>{}</td><td>{}</td></tr>",
                esc(u.name),
                if base.is_empty() {
                    "1".into()
                } else {
                    base.join("&middot;")
                },
                disp.join("<br>")
            );
        }
        h.push_str("</table>\n");
    }
    if !md.log_categories.is_empty() {
        h.push_str(
            "<h2>Log categories</h2>\n<table>\n<tr><th>Name</th><th>Description</th></tr>\n",
        );
        for c in &md.log_categories {
            let _ = writeln!(
                h,
                "<tr><td><code>{}</code></td><td>{}</td></tr>",
                esc(c.name),
                esc(c.description)
            );
        }
        h.push_str("</table>\n");
    }
    h.push_str("</body>\n</html>\n");
    h
}
