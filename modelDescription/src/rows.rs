//! A model's variable table as rows, declared once: each row holds a variable's value reference,
//! name, description, kind, type data (unit, start, bounds) and the accessors into the model's own
//! struct. The `ModelVariables` of the model description, the get/set dispatch by value reference
//! and the start values of a fresh instance all come from the rows ([`Rows`]).
//!
//! Value references are stable by declaration: each row states its own, the rows of one type are
//! kept in value-reference order (so a lookup is a binary search) and [`Rows::check`] refuses a
//! table whose numbers are out of order or repeated. The committed list of a released model is
//! checked separately ([`crate::check_vr_list`]).

use crate::{Causality, Dependencies, Initial, VarType, Variability, Variable};

/// What a variable is.
#[derive(Clone, Copy)]
pub enum RowKind {
    /// causality parameter, variability fixed, initial exact.
    Parameter,
    /// causality input (Real: continuous, Integer/Boolean: discrete).
    Input,
    /// causality output, initial calculated (Real: continuous, Integer/Boolean: discrete), with
    /// what it depends on (`ModelStructure`).
    Output(fn() -> Dependencies),
}

/// One Real variable of the model `M`.
pub struct RealRow<M: 'static> {
    pub vr: u32,
    pub name: &'static str,
    pub description: &'static str,
    pub kind: RowKind,
    pub unit: Option<&'static str>,
    pub display_unit: Option<&'static str>,
    /// The start value (not declared for outputs).
    pub start: f64,
    pub min: Option<f64>,
    pub max: Option<f64>,
    pub get: fn(&M) -> f64,
    /// `None` for outputs.
    pub set: Option<fn(&mut M, f64)>,
}

/// An Integer setter: it may refuse a value the model cannot represent.
pub type SetInteger<M> = fn(&mut M, i32) -> Result<(), String>;

/// One Integer variable of the model `M`; its setter may refuse a value it cannot represent.
pub struct IntegerRow<M: 'static> {
    pub vr: u32,
    pub name: &'static str,
    pub description: &'static str,
    pub kind: RowKind,
    pub start: i32,
    pub min: Option<i32>,
    pub max: Option<i32>,
    pub get: fn(&M) -> i32,
    pub set: Option<SetInteger<M>>,
}

/// One Boolean variable of the model `M`.
pub struct BooleanRow<M: 'static> {
    pub vr: u32,
    pub name: &'static str,
    pub description: &'static str,
    pub kind: RowKind,
    pub start: bool,
    pub get: fn(&M) -> bool,
    pub set: Option<fn(&mut M, bool)>,
}

/// The whole table of a model: its rows of each type, each slice in value-reference order.
pub struct Rows<M: 'static> {
    pub reals: &'static [RealRow<M>],
    pub integers: &'static [IntegerRow<M>],
    pub booleans: &'static [BooleanRow<M>],
}

fn causality(kind: RowKind, real: bool) -> (Causality, Variability, Option<Initial>, Dependencies) {
    let changing = if real {
        Variability::Continuous
    } else {
        Variability::Discrete
    };
    match kind {
        RowKind::Parameter => (
            Causality::Parameter,
            Variability::Fixed,
            Some(Initial::Exact),
            Dependencies::default(),
        ),
        RowKind::Input => (Causality::Input, changing, None, Dependencies::default()),
        RowKind::Output(deps) => (
            Causality::Output,
            changing,
            Some(Initial::Calculated),
            deps(),
        ),
    }
}

fn is_output(kind: RowKind) -> bool {
    matches!(kind, RowKind::Output(_))
}

impl<M: 'static> Rows<M> {
    /// The Real row with this value reference.
    pub fn real(&self, vr: u32) -> Option<&'static RealRow<M>> {
        let rows = self.reals;
        rows.binary_search_by_key(&vr, |r| r.vr)
            .ok()
            .map(|i| &rows[i])
    }
    /// The Integer row with this value reference.
    pub fn integer(&self, vr: u32) -> Option<&'static IntegerRow<M>> {
        let rows = self.integers;
        rows.binary_search_by_key(&vr, |r| r.vr)
            .ok()
            .map(|i| &rows[i])
    }
    /// The Boolean row with this value reference.
    pub fn boolean(&self, vr: u32) -> Option<&'static BooleanRow<M>> {
        let rows = self.booleans;
        rows.binary_search_by_key(&vr, |r| r.vr)
            .ok()
            .map(|i| &rows[i])
    }

    /// The value reference of a variable by name (any type).
    pub fn value_reference(&self, name: &str) -> Option<u32> {
        (self.reals.iter().find(|r| r.name == name).map(|r| r.vr))
            .or_else(|| self.integers.iter().find(|r| r.name == name).map(|r| r.vr))
            .or_else(|| self.booleans.iter().find(|r| r.name == name).map(|r| r.vr))
    }

    /// `fmi2GetReal` of one variable.
    pub fn get_real(&self, m: &M, vr: u32) -> Option<f64> {
        self.real(vr).map(|r| (r.get)(m))
    }
    /// `fmi2SetReal` of one variable (the FMI layer has checked causality, finiteness and bounds).
    pub fn set_real(&self, m: &mut M, vr: u32, v: f64) -> Result<(), String> {
        let r = self
            .real(vr)
            .ok_or_else(|| format!("value reference {vr} is not a Real"))?;
        let set = r
            .set
            .ok_or_else(|| format!("{} (vr {vr}) cannot be set", r.name))?;
        set(m, v);
        Ok(())
    }
    /// `fmi2GetInteger` of one variable.
    pub fn get_integer(&self, m: &M, vr: u32) -> Option<i32> {
        self.integer(vr).map(|r| (r.get)(m))
    }
    /// `fmi2SetInteger` of one variable (refuses a value outside the declared bounds).
    pub fn set_integer(&self, m: &mut M, vr: u32, v: i32) -> Result<(), String> {
        let r = self
            .integer(vr)
            .ok_or_else(|| format!("value reference {vr} is not an Integer"))?;
        let set = r
            .set
            .ok_or_else(|| format!("{} (vr {vr}) cannot be set", r.name))?;
        if r.min.is_some_and(|lo| v < lo) || r.max.is_some_and(|hi| v > hi) {
            return Err(format!(
                "{} = {v} is outside [{}, {}]",
                r.name,
                r.min.unwrap_or(i32::MIN),
                r.max.unwrap_or(i32::MAX)
            ));
        }
        set(m, v)
    }
    /// `fmi2GetBoolean` of one variable.
    pub fn get_boolean(&self, m: &M, vr: u32) -> Option<bool> {
        self.boolean(vr).map(|r| (r.get)(m))
    }
    /// `fmi2SetBoolean` of one variable.
    pub fn set_boolean(&self, m: &mut M, vr: u32, v: bool) -> Result<(), String> {
        let r = self
            .boolean(vr)
            .ok_or_else(|| format!("value reference {vr} is not a Boolean"))?;
        let set = r
            .set
            .ok_or_else(|| format!("{} (vr {vr}) cannot be set", r.name))?;
        set(m, v);
        Ok(())
    }

    /// Write every settable row's start value into `m` (a fresh instance's values).
    pub fn apply_starts(&self, m: &mut M) -> Result<(), String> {
        for r in self.reals {
            if let Some(set) = r.set {
                set(m, r.start);
            }
        }
        for r in self.integers {
            if let Some(set) = r.set {
                set(m, r.start).map_err(|e| format!("start of {}: {e}", r.name))?;
            }
        }
        for r in self.booleans {
            if let Some(set) = r.set {
                set(m, r.start);
            }
        }
        Ok(())
    }

    /// The `ModelVariables`: the Reals, then the Integers, then the Booleans, each in
    /// value-reference order.
    pub fn variables(&self) -> Vec<Variable> {
        let mut out =
            Vec::with_capacity(self.reals.len() + self.integers.len() + self.booleans.len());
        for r in self.reals {
            let (causality, variability, initial, dependencies) = causality(r.kind, true);
            out.push(Variable {
                name: r.name,
                value_reference: r.vr,
                description: r.description,
                causality,
                variability,
                initial,
                var_type: VarType::Real {
                    start: (!is_output(r.kind)).then_some(r.start),
                    min: r.min,
                    max: r.max,
                    unit: r.unit,
                    display_unit: r.display_unit,
                },
                dependencies,
            });
        }
        for r in self.integers {
            let (causality, variability, initial, dependencies) = causality(r.kind, false);
            out.push(Variable {
                name: r.name,
                value_reference: r.vr,
                description: r.description,
                causality,
                variability,
                initial,
                var_type: VarType::Integer {
                    start: (!is_output(r.kind)).then_some(r.start),
                    min: r.min,
                    max: r.max,
                },
                dependencies,
            });
        }
        for r in self.booleans {
            let (causality, variability, initial, dependencies) = causality(r.kind, false);
            out.push(Variable {
                name: r.name,
                value_reference: r.vr,
                description: r.description,
                causality,
                variability,
                initial,
                var_type: VarType::Boolean {
                    start: (!is_output(r.kind)).then_some(r.start),
                },
                dependencies,
            });
        }
        out
    }

    /// Every defect of the table, for the model's tests: value references out of order or
    /// repeated (across all types), repeated names, a start outside its bounds, a settable row
    /// without a setter or an output with one, and accessors that do not address one field of
    /// their own: on `m` (an instance with the start values), setting each row to a new value
    /// must read back from that row and leave every other row unchanged.
    pub fn check(&self, m: &mut M) -> Vec<String> {
        let mut errors = Vec::new();
        let mut vrs = Vec::new();
        let mut names: Vec<&str> = Vec::new();
        let orders = [
            ("Real", self.reals.iter().map(|r| r.vr).collect::<Vec<_>>()),
            ("Integer", self.integers.iter().map(|r| r.vr).collect()),
            ("Boolean", self.booleans.iter().map(|r| r.vr).collect()),
        ];
        for (t, v) in &orders {
            if v.windows(2).any(|w| w[0] >= w[1]) {
                errors.push(format!(
                    "the {t} rows are not in increasing value-reference order"
                ));
            }
            vrs.extend(v.iter().copied());
        }
        names.extend(self.reals.iter().map(|r| r.name));
        names.extend(self.integers.iter().map(|r| r.name));
        names.extend(self.booleans.iter().map(|r| r.name));
        let mut sorted = vrs.clone();
        sorted.sort_unstable();
        if sorted.windows(2).any(|w| w[0] == w[1]) {
            errors.push("a value reference is used twice".into());
        }
        let mut sorted_names = names.clone();
        sorted_names.sort_unstable();
        for w in sorted_names.windows(2) {
            if w[0] == w[1] {
                errors.push(format!("{} is declared twice", w[0]));
            }
        }
        for r in self.reals {
            if r.min.is_some_and(|lo| r.start < lo) || r.max.is_some_and(|hi| r.start > hi) {
                errors.push(format!("{}: start {} outside its bounds", r.name, r.start));
            }
            if r.set.is_some() == is_output(r.kind) {
                errors.push(format!(
                    "{}: a setter exactly when it is not an output",
                    r.name
                ));
            }
        }
        for r in self.integers {
            if r.min.is_some_and(|lo| r.start < lo) || r.max.is_some_and(|hi| r.start > hi) {
                errors.push(format!("{}: start {} outside its bounds", r.name, r.start));
            }
            if r.set.is_some() == is_output(r.kind) {
                errors.push(format!(
                    "{}: a setter exactly when it is not an output",
                    r.name
                ));
            }
        }
        for r in self.booleans {
            if r.set.is_some() == is_output(r.kind) {
                errors.push(format!(
                    "{}: a setter exactly when it is not an output",
                    r.name
                ));
            }
        }
        self.check_accessors(m, &mut errors);
        errors
    }

    /// All values, to compare before and after a set.
    fn snapshot(&self, m: &M) -> (Vec<f64>, Vec<i32>, Vec<bool>) {
        (
            self.reals.iter().map(|r| (r.get)(m)).collect(),
            self.integers.iter().map(|r| (r.get)(m)).collect(),
            self.booleans.iter().map(|r| (r.get)(m)).collect(),
        )
    }

    fn check_accessors(&self, m: &mut M, errors: &mut Vec<String>) {
        let mut check = |m: &mut M, name: &str, change: &dyn Fn(&mut M) -> Option<String>| {
            let before = self.snapshot(m);
            if let Some(e) = change(m) {
                errors.push(format!("{name}: {e}"));
                return;
            }
            let after = self.snapshot(m);
            let mut changed: Vec<&str> = Vec::new();
            for (i, r) in self.reals.iter().enumerate() {
                if before.0[i].to_bits() != after.0[i].to_bits() {
                    changed.push(r.name);
                }
            }
            for (i, r) in self.integers.iter().enumerate() {
                if before.1[i] != after.1[i] {
                    changed.push(r.name);
                }
            }
            for (i, r) in self.booleans.iter().enumerate() {
                if before.2[i] != after.2[i] {
                    changed.push(r.name);
                }
            }
            if changed != [name] {
                errors.push(format!("setting {name} changed {changed:?}"));
            }
        };
        for r in self.reals {
            let Some(set) = r.set else { continue };
            let old = (r.get)(m);
            // a value inside the bounds that differs from the current one
            let new = match (r.min, r.max) {
                (Some(lo), Some(hi)) if lo < hi => {
                    if old == hi {
                        lo + (hi - lo) * 0.25
                    } else {
                        old + (hi - old) * 0.5
                    }
                }
                _ => old + 1.0,
            };
            check(m, r.name, &|m| {
                set(m, new);
                ((r.get)(m) != new).then(|| format!("set {new}, read {}", (r.get)(m)))
            });
            set(m, old);
        }
        for r in self.integers {
            let Some(set) = r.set else { continue };
            let old = (r.get)(m);
            let new = if r.max.is_some_and(|hi| old >= hi) {
                old - 1
            } else {
                old + 1
            };
            if r.min.is_some_and(|lo| new < lo) {
                continue; // a single allowed value
            }
            check(m, r.name, &|m| match set(m, new) {
                Err(e) => Some(e),
                Ok(()) => ((r.get)(m) != new).then(|| format!("set {new}, read {}", (r.get)(m))),
            });
            let _ = set(m, old);
        }
        for r in self.booleans {
            let Some(set) = r.set else { continue };
            let old = (r.get)(m);
            check(m, r.name, &|m| {
                set(m, !old);
                ((r.get)(m) == old).then(|| "the value did not change".to_string())
            });
            set(m, old);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Default)]
    struct M {
        a: f64,
        b: f64,
        n: i32,
        y: f64,
    }

    fn real(vr: u32, name: &'static str, get: fn(&M) -> f64, set: fn(&mut M, f64)) -> RealRow<M> {
        RealRow {
            vr,
            name,
            description: "",
            kind: RowKind::Parameter,
            unit: None,
            display_unit: None,
            start: 1.0,
            min: Some(0.0),
            max: Some(10.0),
            get,
            set: Some(set),
        }
    }

    #[test]
    fn a_sound_table_dispatches_by_value_reference() {
        let reals: &'static [RealRow<M>] = Box::leak(Box::new([
            real(3, "a", |m| m.a, |m, v| m.a = v),
            real(7, "b", |m| m.b, |m, v| m.b = v),
            RealRow {
                kind: RowKind::Output(Dependencies::default),
                set: None,
                ..real(9, "y", |m| m.y, |_, _| {})
            },
        ]));
        let integers: &'static [IntegerRow<M>] = Box::leak(Box::new([IntegerRow {
            vr: 3,
            name: "n",
            description: "",
            kind: RowKind::Parameter,
            start: 2,
            min: Some(0),
            max: Some(5),
            get: |m: &M| m.n,
            set: Some(|m: &mut M, v| {
                m.n = v;
                Ok(())
            }),
        }]));
        let rows = Rows {
            reals,
            integers,
            booleans: &[],
        };
        let mut m = M::default();
        assert_eq!(rows.apply_starts(&mut m), Ok(()));
        assert_eq!((m.a, m.b, m.n), (1.0, 1.0, 2));
        // value references are unique across the types of one model (the table's rule):
        // check() refuses Integer 3 next to Real 3
        assert!(rows.check(&mut m).iter().any(|e| e.contains("used twice")));
        assert_eq!(rows.set_real(&mut m, 7, 4.0), Ok(()));
        assert_eq!(rows.get_real(&m, 7), Some(4.0));
        assert!(rows.set_real(&mut m, 9, 1.0).is_err(), "an output");
        assert!(rows.set_real(&mut m, 4, 1.0).is_err(), "no such vr");
        assert!(rows.set_integer(&mut m, 3, 6).is_err(), "outside [0, 5]");
        assert_eq!(rows.value_reference("b"), Some(7));
        let vars = rows.variables();
        assert_eq!(vars.len(), 4);
        assert!(matches!(
            vars[2].var_type,
            VarType::Real { start: None, .. }
        ));
    }

    #[test]
    fn check_finds_two_rows_writing_one_field_and_rows_out_of_order() {
        let reals: &'static [RealRow<M>] = Box::leak(Box::new([
            real(1, "a", |m| m.a, |m, v| m.a = v),
            real(2, "b", |m| m.b, |m, v| m.a = v), // writes a's field
        ]));
        let rows = Rows {
            reals,
            integers: &[],
            booleans: &[],
        };
        let errors = rows.check(&mut M::default());
        assert!(errors.iter().any(|e| e.starts_with("b:")), "{errors:?}");
        let reals: &'static [RealRow<M>] = Box::leak(Box::new([
            real(2, "a", |m| m.a, |m, v| m.a = v),
            real(1, "b", |m| m.b, |m, v| m.b = v),
        ]));
        let rows = Rows {
            reals,
            integers: &[],
            booleans: &[],
        };
        let errors = rows.check(&mut M::default());
        assert!(errors.iter().any(|e| e.contains("order")), "{errors:?}");
    }
}
