//! A generic element tree read with quick-xml, and the lexical forms of the XSD simple
//! types used by fmi2ModelDescription.xsd.

use quick_xml::events::{BytesStart, Event};
use quick_xml::Reader;

/// A generic XML element.
#[derive(Debug, Default)]
pub(crate) struct Elem {
    pub name: String,
    pub attrs: Vec<(String, String)>,
    pub children: Vec<Elem>,
}

impl Elem {
    pub fn attr(&self, k: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(a, _)| a == k)
            .map(|(_, v)| v.as_str())
    }
    pub fn child(&self, n: &str) -> Option<&Elem> {
        self.children.iter().find(|c| c.name == n)
    }
}

fn start_elem(e: &BytesStart) -> Result<Elem, String> {
    let name = String::from_utf8_lossy(e.name().as_ref()).into_owned();
    let mut attrs = Vec::new();
    for a in e.attributes() {
        let a = a.map_err(|x| format!("<{name}>: {x}"))?;
        let k = String::from_utf8_lossy(a.key.as_ref()).into_owned();
        let v = a
            .unescape_value()
            .map_err(|x| format!("<{name}> {k}: {x}"))?
            .into_owned();
        attrs.push((k, v));
    }
    Ok(Elem {
        name,
        attrs,
        children: Vec::new(),
    })
}

pub(crate) fn tree(xml: &str) -> Result<Elem, String> {
    let mut r = Reader::from_str(xml);
    r.config_mut().trim_text(true);
    let mut stack: Vec<Elem> = vec![Elem::default()];
    loop {
        match r
            .read_event()
            .map_err(|e| format!("not well formed: {e}"))?
        {
            Event::Start(e) => stack.push(start_elem(&e)?),
            Event::Empty(e) => {
                let el = start_elem(&e)?;
                stack.last_mut().ok_or("internal")?.children.push(el);
            }
            Event::End(_) => {
                let el = stack.pop().ok_or("internal")?;
                stack
                    .last_mut()
                    .ok_or("unbalanced end tag")?
                    .children
                    .push(el);
            }
            Event::Text(t) if !t.unescape().map_err(|e| e.to_string())?.trim().is_empty() => {
                return Err("unexpected character data".into());
            }
            Event::Eof => break,
            _ => {}
        }
    }
    let mut doc = stack.pop().ok_or("internal")?;
    if !stack.is_empty() {
        return Err("not well formed: unclosed element".into());
    }
    if doc.children.len() != 1 {
        return Err(format!("{} root elements", doc.children.len()));
    }
    doc.children.pop().ok_or_else(|| "no root".into())
}

pub(crate) fn is_double(s: &str) -> bool {
    // xs:double: (+|-)?(digits(.digits?)?|.digits)([eE](+|-)?digits)? | INF | -INF | NaN.
    if matches!(s, "INF" | "-INF" | "+INF" | "NaN") {
        return true;
    }
    let b = s.as_bytes();
    let mut i = 0;
    if i < b.len() && (b[i] == b'+' || b[i] == b'-') {
        i += 1;
    }
    let d0 = i;
    while i < b.len() && b[i].is_ascii_digit() {
        i += 1;
    }
    let mut digits = i - d0;
    if i < b.len() && b[i] == b'.' {
        i += 1;
        let f0 = i;
        while i < b.len() && b[i].is_ascii_digit() {
            i += 1;
        }
        digits += i - f0;
    }
    if digits == 0 {
        return false;
    }
    if i < b.len() && (b[i] == b'e' || b[i] == b'E') {
        i += 1;
        if i < b.len() && (b[i] == b'+' || b[i] == b'-') {
            i += 1;
        }
        let e0 = i;
        while i < b.len() && b[i].is_ascii_digit() {
            i += 1;
        }
        if i == e0 {
            return false;
        }
    }
    i == b.len()
}

pub(crate) fn is_int(s: &str) -> bool {
    s.parse::<i32>().is_ok() && !s.starts_with('+')
}

pub(crate) fn is_uint(s: &str) -> bool {
    s.parse::<u32>().is_ok() && !s.starts_with('+')
}

pub(crate) fn is_bool(s: &str) -> bool {
    matches!(s, "true" | "false" | "1" | "0")
}
