//! A committed list of value references (`name,type,vr[,retired]` rows, `#` comments) and the check
//! of a table against it: the value references of a released FMU stay stable by declaration, not
//! by the order of the table's rows.
//!
//! The rules: every variable of the table has a row with its name, type and value reference; every
//! row not marked `retired` names a variable of the table (the list is complete); no two rows share
//! a type and value reference (a retired variable's number is never given to another).

use crate::{ModelDescription, VarType};
use std::collections::HashSet;

/// One row of the list.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct VrRow<'a> {
    pub name: &'a str,
    /// `Real`, `Integer` or `Boolean`, as the XML element.
    pub type_name: &'a str,
    pub vr: u32,
    /// The variable was removed; its number stays reserved.
    pub retired: bool,
}

/// Parse the list (the header row `name,type,vr` and `#` comments are skipped).
pub fn parse_vr_list(text: &str) -> Result<Vec<VrRow<'_>>, String> {
    let mut rows = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') || line.starts_with("name,") {
            continue;
        }
        let f: Vec<&str> = line.split(',').map(str::trim).collect();
        let (name, type_name, vr, status) = match f.as_slice() {
            [n, t, v] => (*n, *t, *v, ""),
            [n, t, v, s] => (*n, *t, *v, *s),
            _ => {
                return Err(format!(
                    "line {}: want name,type,vr[,retired]: {line}",
                    i + 1
                ))
            }
        };
        let vr = vr
            .parse()
            .map_err(|e| format!("line {}: value reference {vr:?}: {e}", i + 1))?;
        let retired = match status {
            "" => false,
            "retired" => true,
            s => return Err(format!("line {}: unknown status {s:?}", i + 1)),
        };
        rows.push(VrRow {
            name,
            type_name,
            vr,
            retired,
        });
    }
    Ok(rows)
}

fn type_name(t: &VarType) -> &'static str {
    match t {
        VarType::Real { .. } => "Real",
        VarType::Integer { .. } => "Integer",
        VarType::Boolean { .. } => "Boolean",
    }
}

/// Every difference between the table and the committed list (empty: they agree).
pub fn check_vr_list(md: &ModelDescription, list: &str) -> Vec<String> {
    let rows = match parse_vr_list(list) {
        Ok(r) => r,
        Err(e) => return vec![e],
    };
    let mut errors = Vec::new();
    let mut seen = HashSet::new();
    for r in &rows {
        if !seen.insert((r.type_name, r.vr)) {
            errors.push(format!(
                "{} {} is listed twice ({})",
                r.type_name, r.vr, r.name
            ));
        }
    }
    for v in &md.variables {
        let t = type_name(&v.var_type);
        match rows.iter().find(|r| r.name == v.name) {
            None => errors.push(format!(
                "{} ({t} {}) is not in the list: append the row `{},{t},{}`",
                v.name, v.value_reference, v.name, v.value_reference
            )),
            Some(r) if r.retired => errors.push(format!("{} is listed as retired", v.name)),
            Some(r) if (r.type_name, r.vr) != (t, v.value_reference) => errors.push(format!(
                "{}: {t} {} in the table, {} {} in the list",
                v.name, v.value_reference, r.type_name, r.vr
            )),
            Some(_) => {}
        }
    }
    for r in rows.iter().filter(|r| !r.retired) {
        if md.by_name(r.name).is_none() {
            errors.push(format!(
                "{} ({} {}) is listed but not in the table: mark it retired",
                r.name, r.type_name, r.vr
            ));
        }
    }
    errors
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::example::example;

    #[test]
    fn the_list_of_a_table_passes_and_every_kind_of_drift_fails() {
        let md = example();
        let type_of = |v: &crate::Variable| type_name(&v.var_type);
        let rows: Vec<String> = (md.variables.iter())
            .map(|v| format!("{},{},{}", v.name, type_of(v), v.value_reference))
            .collect();
        let list = format!("# comment\nname,type,vr\n{}\n", rows.join("\n"));
        assert_eq!(check_vr_list(&md, &list), Vec::<String>::new());
        // a moved value reference
        let mut moved = md.clone();
        moved.variables[0].value_reference += 1000;
        assert!(!check_vr_list(&moved, &list).is_empty());
        // a variable removed without retiring its row, then retired
        let mut removed = md.clone();
        let gone = removed.variables.remove(0);
        assert!(!check_vr_list(&removed, &list).is_empty());
        let retired = list.replacen(&rows[0], &format!("{},retired", rows[0]), 1);
        assert_eq!(check_vr_list(&removed, &retired), Vec::<String>::new());
        // the retired number given to a new variable
        let mut reused = removed.clone();
        let mut new = gone.clone();
        new.name = "brand_new";
        reused.variables.push(new);
        let appended = format!(
            "{retired}brand_new,{},{}\n",
            type_of(&gone),
            gone.value_reference
        );
        assert!(check_vr_list(&reused, &appended)
            .iter()
            .any(|e| e.contains("twice")));
    }
}
