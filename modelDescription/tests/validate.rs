//! `validate` accepts the example table and catches each broken rule (one mutation per
//! case, and the message names the rule).

use model_description::example::example;
use model_description::*;

fn find<'a>(md: &'a mut ModelDescription, name: &str) -> &'a mut Variable {
    md.variables.iter_mut().find(|v| v.name == name).unwrap()
}

fn real_mut(v: &mut Variable) -> (&mut Option<f64>, &mut Option<f64>, &mut Option<f64>) {
    match &mut v.var_type {
        VarType::Real {
            start, min, max, ..
        } => (start, min, max),
        _ => panic!("not Real"),
    }
}

#[test]
fn example_is_valid() {
    validate(&example()).unwrap();
}

#[test]
fn each_broken_rule_is_reported() {
    type Edit = fn(&mut ModelDescription);
    let cases: Vec<(&str, Edit)> = vec![
        ("parameter without start", |m| {
            *real_mut(find(m, "m_s")).0 = None
        }),
        ("parameter with initial calculated", |m| {
            find(m, "m_s").initial = Some(Initial::Calculated)
        }),
        ("parameter with initial approx", |m| {
            find(m, "m_s").initial = Some(Initial::Approx)
        }),
        ("output initial calculated with start", |m| {
            *real_mut(find(m, "roll_angle")).0 = Some(0.0)
        }),
        ("output default initial with start", |m| {
            find(m, "wheel_lift").var_type = VarType::Boolean { start: Some(false) }
        }),
        ("output initial exact without start", |m| {
            *real_mut(find(m, "roll_rate")).0 = None
        }),
        ("output initial approx without start", |m| {
            *real_mut(find(m, "lateral_acceleration")).0 = None
        }),
        ("input without start", |m| {
            *real_mut(find(m, "steer")).0 = None
        }),
        ("input with initial", |m| {
            find(m, "steer").initial = Some(Initial::Exact)
        }),
        ("independent with start", |m| {
            *real_mut(find(m, "time")).0 = Some(0.0)
        }),
        ("independent with initial", |m| {
            find(m, "time").initial = Some(Initial::Exact)
        }),
        ("independent discrete", |m| {
            find(m, "time").variability = Variability::Discrete
        }),
        ("two independents", |m| {
            let mut t = m.variables[0].clone();
            t.name = "time2";
            t.value_reference = 500;
            m.variables.push(t);
        }),
        ("parameter continuous", |m| {
            find(m, "m_s").variability = Variability::Continuous
        }),
        ("parameter constant", |m| {
            find(m, "m_s").variability = Variability::Constant
        }),
        ("input fixed", |m| {
            find(m, "steer").variability = Variability::Fixed
        }),
        ("input constant", |m| {
            find(m, "steer").variability = Variability::Constant
        }),
        ("output tunable", |m| {
            find(m, "roll_rate").variability = Variability::Tunable
        }),
        ("calculatedParameter continuous", |m| {
            find(m, "total_mass").variability = Variability::Continuous
        }),
        ("calculatedParameter initial exact", |m| {
            let v = find(m, "total_mass");
            v.initial = Some(Initial::Exact);
            *real_mut(v).0 = Some(1.0);
        }),
        ("constant output initial calculated", |m| {
            find(m, "pi").initial = Some(Initial::Calculated)
        }),
        ("constant without start", |m| {
            *real_mut(find(m, "pi")).0 = None
        }),
        ("integer continuous", |m| {
            find(m, "solver_status").variability = Variability::Continuous
        }),
        ("boolean continuous", |m| {
            find(m, "wheel_lift").variability = Variability::Continuous
        }),
        ("start below min", |m| {
            *real_mut(find(m, "m_s")).0 = Some(50.0)
        }),
        ("start above max", |m| {
            *real_mut(find(m, "steer_max")).0 = Some(2.0)
        }),
        ("min above max", |m| *real_mut(find(m, "m_s")).1 = Some(2e5)),
        ("integer start above max", |m| {
            find(m, "controller").var_type = VarType::Integer {
                start: Some(3),
                min: Some(0),
                max: Some(2),
            }
        }),
        ("integer min above max", |m| {
            find(m, "gear").var_type = VarType::Integer {
                start: Some(1),
                min: Some(5),
                max: Some(2),
            }
        }),
        ("NaN start", |m| {
            *real_mut(find(m, "gain")).0 = Some(f64::NAN)
        }),
        ("infinite max", |m| {
            *real_mut(find(m, "gain")).2 = Some(f64::INFINITY)
        }),
        ("duplicate name", |m| find(m, "gain").name = "m_s"),
        ("duplicate value reference", |m| {
            find(m, "gain").value_reference = 20
        }),
        ("duplicate value reference across types", |m| {
            find(m, "drc").value_reference = 20
        }),
        ("unknown unit", |m| {
            if let VarType::Real { unit, .. } = &mut find(m, "m_s").var_type {
                *unit = Some("lb");
            }
        }),
        ("display unit of another unit", |m| {
            if let VarType::Real { display_unit, .. } = &mut find(m, "ambient").var_type {
                *display_unit = Some("deg");
            }
        }),
        ("display unit without unit", |m| {
            if let VarType::Real { unit, .. } = &mut find(m, "steer_max").var_type {
                *unit = None;
            }
        }),
        ("missing description", |m| find(m, "gain").description = ""),
        ("blank description", |m| find(m, "gain").description = "  "),
        ("empty name", |m| find(m, "gain").name = ""),
        ("newline in name", |m| find(m, "gain").name = "ga\nin"),
        ("tab in name", |m| find(m, "gain").name = "ga\tin"),
        ("duplicate unit", |m| {
            let u = m.units[2].clone();
            m.units.push(u);
        }),
        ("duplicate display unit", |m| {
            let d = m.units[0].display_units[0].clone();
            m.units[0].display_units.push(d);
        }),
        ("zero display factor", |m| {
            m.units[0].display_units[0].factor = 0.0
        }),
        ("duplicate log category", |m| {
            let c = m.log_categories[0].clone();
            m.log_categories.push(c);
        }),
        ("stop before start", |m| {
            m.default_experiment.stop_time = -1.0
        }),
        ("zero step", |m| m.default_experiment.step_size = 0.0),
        ("negative tolerance", |m| {
            m.default_experiment.tolerance = Some(-1.0)
        }),
        ("model identifier not C", |m| {
            m.model_identifier = "Truck Plant"
        }),
        ("model identifier leading digit", |m| {
            m.model_identifier = "1Truck"
        }),
        ("empty model name", |m| m.model_name = ""),
        ("no variables", |m| m.variables.clear()),
    ];
    let mut failures = Vec::new();
    for (what, f) in cases {
        let mut md = example();
        f(&mut md);
        match validate(&md) {
            Ok(()) => failures.push(format!("{what}: accepted")),
            Err(problems) => {
                assert!(!problems.is_empty());
                eprintln!("{what}: {problems:?}");
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// Messages name the variable and the rule, so a model author can act on them.
#[test]
fn messages_are_specific() {
    let mut md = example();
    *real_mut(find(&mut md, "m_s")).0 = None;
    find(&mut md, "roll_angle").variability = Variability::Tunable;
    let p = validate(&md).unwrap_err();
    assert!(
        p.iter()
            .any(|m| m.contains("\"m_s\"") && m.contains("start")),
        "{p:?}"
    );
    assert!(
        p.iter()
            .any(|m| m.contains("\"roll_angle\"") && m.contains("not allowed")),
        "{p:?}"
    );
    assert_eq!(p.len(), 2, "{p:?}");
}
