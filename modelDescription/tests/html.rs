//! The documentation page lists every variable and escapes text.

use model_description::example::example;
use model_description::*;

#[test]
fn lists_every_variable_with_escaped_text() {
    let md = example();
    let html = to_html(&md);
    assert!(html.starts_with("<!DOCTYPE html>"));
    for v in &md.variables {
        let row = format!(
            "<tr><td><code>{}</code></td><td>{}</td><td>{}</td>",
            v.name,
            v.causality.as_str(),
            v.variability.as_str()
        );
        assert_eq!(html.matches(&row).count(), 1, "row of {}", v.name);
    }
    // Raw specials from the descriptions never appear unescaped.
    assert!(!html.contains("<escaping>"));
    assert!(html.contains("&amp; &lt;escaping&gt; &quot;tests&quot;"));
    assert!(html.contains("Steer limit &#39;both axles&#39;"));
    assert!(html.contains("(phi &gt; 0: CG moves to -y)"));
    assert!(html.contains(&guid(&md)));
    // Angles in SI with the display value: steer_max = pi/6 rad = 30 deg, max pi/2 = 90 deg.
    let pi6 = format!("{:?}", std::f64::consts::FRAC_PI_6);
    assert!(html.contains(&format!("{pi6} <span class=\"du\">(30 deg)</span>")));
    assert!(html.contains("1.5707963267948966 <span class=\"du\">(90 deg)</span>"));
    // Kelvin shown in degC via the offset: 293.15 K = 20 degC.
    assert!(html.contains("293.15 <span class=\"du\">(20 degC)</span>"));
    // Tags balance (a cheap structural check).
    for tag in ["table", "tr", "td", "th", "code", "h2"] {
        assert_eq!(
            html.matches(&format!("<{tag}>")).count() + html.matches(&format!("<{tag} ")).count(),
            html.matches(&format!("</{tag}>")).count(),
            "<{tag}> unbalanced"
        );
    }
}

#[test]
fn hostile_names_are_escaped() {
    let mut md = example();
    md.model_name = "<script>alert(1)</script>";
    md.variables[12].description = "a<b && c>d";
    let html = to_html(&md);
    assert!(!html.contains("<script>"));
    assert!(html.contains("&lt;script&gt;alert(1)&lt;/script&gt;"));
    assert!(html.contains("a&lt;b &amp;&amp; c&gt;d"));
}
