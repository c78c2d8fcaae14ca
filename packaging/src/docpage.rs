//! The project's sections of `documentation/index.html` (the page an FMI tool shows a user
//! who has only the `.fmu`): how to connect the FMU to a truck (the coupling table from
//! [`crate::coupling`], the sign conventions, the communication step, the closed-loop
//! figure), the reference result with its plot, and the licences.

use std::fmt::Write as _;

use model_description::{ModelDescription, Section, VarType};

use crate::coupling::{Side, COMMUNICATION_STEP, FREE_INPUTS, LINKS};
use crate::licenses::LICENSE_DIR;
use crate::reference::{NOT_REPRODUCIBLE, REF_DIR, WIND_SPEED, WIND_T0};

/// File names inside `documentation/`.
pub const CLOSED_LOOP_SVG: &str = "closed_loop.svg";
pub const RESULT_SVG: &str = "result.svg";

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn unit_of(md: &ModelDescription, name: &str) -> String {
    match md.by_name(name).map(|v| &v.var_type) {
        Some(VarType::Real { unit: Some(u), .. }) => (*u).to_owned(),
        Some(VarType::Real { .. }) => "1".into(),
        Some(VarType::Integer { .. }) => "Integer".into(),
        Some(VarType::Boolean { .. }) => "Boolean".into(),
        None => "?".into(),
    }
}

fn description(md: &ModelDescription, name: &str) -> String {
    md.by_name(name)
        .map(|v| esc(v.description))
        .unwrap_or_default()
}

/// The sections for `this` FMU (`plant` and `controller` are both FMUs' tables, for the
/// units and descriptions of the coupling table).
pub fn sections(
    this: &ModelDescription,
    plant: &ModelDescription,
    controller: &ModelDescription,
) -> Vec<Section> {
    let table = |side: Side| match side {
        Side::Plant => plant,
        Side::Controller => controller,
    };
    let other = |side: Side| match side {
        Side::Plant => Side::Controller,
        Side::Controller => Side::Plant,
    };
    let id = this.model_identifier;

    let mut c = String::new();
    let _ = writeln!(
        c,
        "<p>This FMU is one half of a closed loop: <code>TruckPlant</code> (a heavy truck, or \
your own truck model with the same outputs) and <code>RolloverController</code> (the rollover \
controller). Connect the variables below, exchange them every <b>{COMMUNICATION_STEP} s</b> \
(the default experiment's step and the controller's sample time <code>Ts</code>; the controller \
acts once per communication step, so a longer step is a slower controller, a shorter one is \
accepted), and step both FMUs over the same interval. Jacobi (both FMUs read the other's \
outputs at the same communication point, then both step) and Gauss-Seidel both work; the \
reference result below is Jacobi.</p>\n\
<p><img src=\"{CLOSED_LOOP_SVG}\" alt=\"closed loop of the two FMUs\" style=\"max-width:100%\"></p>\n\
<table>\n<tr><th>#</th><th>from (output)</th><th>to (input)</th><th>unit</th><th>meaning</th></tr>"
    );
    for (i, l) in LINKS.iter().enumerate() {
        let from = l.from.model_identifier();
        let to = other(l.from).model_identifier();
        let mark = |fmu: &str, var: &str| {
            if fmu == id {
                format!("<b>{fmu}.<code>{var}</code></b>")
            } else {
                format!("{fmu}.<code>{var}</code>")
            }
        };
        let _ = writeln!(
            c,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            i + 1,
            mark(from, l.from_var),
            mark(to, l.to_var),
            esc(&unit_of(table(l.from), l.from_var)),
            description(table(l.from), l.from_var)
        );
    }
    c.push_str("</table>\n<p>Inputs no connection drives:</p>\n<ul>\n");
    for (side, name, what) in FREE_INPUTS {
        let _ = writeln!(
            c,
            "<li>{}.<code>{name}</code>: {}</li>",
            side.model_identifier(),
            esc(what)
        );
    }
    c.push_str(
        "</ul>\n<p><b>Sign conventions</b> (SI units throughout; angles in rad, shown in deg): \
x forward, y left, z up. A roll angle <code>phi &gt; 0</code> moves the \
sprung mass to -y; a wind or a road bank that pushes the truck to +y is positive. <code>LTR = (Fz_right - Fz_left) / sum Fz</code>, so a +y wind gives \
LTR &lt; 0; |LTR| &gt; 1 means the wheels of one side have lifted (not clipped). Brake torques \
are &gt;= 0.</p>\n\
<p><b>Sensors</b>: the controller's default observer (<code>obs_model</code> = 2) expects a \
truck's sensors, as TruckPlant's <code>*_meas</code> outputs are: the body gyro's absolute \
roll rate, the accelerometer's lateral specific force, the suspension roll angle and the yaw \
gyro. The paper's observer (<code>obs_model</code> 0 or 1) expects a road-relative roll rate \
and a kinematic lateral acceleration: connect TruckPlant's <code>roll_rate_rel_meas</code> and \
<code>lateral_acceleration_kin_meas</code> to it instead. To control your own truck model, give \
the controller its measurements in these conventions and set the controller's vehicle \
parameters (same names as TruckPlant's) to your truck.</p>\n",
    );

    let mut r = String::new();
    let _ = writeln!(
        r,
        "<p>A reference result, laid out as the FMI project's Reference FMUs carry theirs: \
<code>{REF_DIR}/{id}_out.csv</code> holds the outputs of the default experiment (0 to {} s) with \
the inputs of <code>{REF_DIR}/{id}_in.csv</code>, one row per communication point \
(<code>{REF_DIR}/fmi-ls-manifest.xml</code> names both). Both FMUs' files come from one run of \
the closed loop above, with all parameters at their defaults and a {:.0} km/h side wind from \
t = {WIND_T0} s on (TruckPlant's <code>wind_speed</code> input). Replaying the input file \
(inputs set at each communication point, outputs read after each step) reproduces the output \
file exactly, for example with fmpy: <code>fmpy.simulate_fmu(\"{id}.fmu\", \
input=fmpy.util.read_csv(\"{id}_in.csv\"), output_interval={COMMUNICATION_STEP})</code>.{}</p>\n\
<p><img src=\"{RESULT_SVG}\" alt=\"reference result\" style=\"max-width:100%\"></p>",
        this.default_experiment.stop_time,
        WIND_SPEED * 3.6,
        if this.by_name(NOT_REPRODUCIBLE[0]).is_some() {
            format!(
                " <code>{}</code> is left out: it is the solver's wall-clock time.",
                NOT_REPRODUCIBLE[0]
            )
        } else {
            String::new()
        }
    );

    let l = format!(
        "<p>This FMU: {}. The licence texts of the project and of every crate compiled into \
<code>binaries/linux64</code> are in <code>{LICENSE_DIR}/</code>; \
<a href=\"licenses/README.txt\">licenses/README.txt</a> lists each crate, its licence and its \
files.</p>\n",
        esc(this.license)
    );

    vec![
        Section {
            id: "coupling".into(),
            title: "Connecting it to a truck".into(),
            html: c,
        },
        Section {
            id: "reference".into(),
            title: "Reference result".into(),
            html: r,
        },
        Section {
            id: "licenses".into(),
            title: "Licences".into(),
            html: l,
        },
    ]
}
