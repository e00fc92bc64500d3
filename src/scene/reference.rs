//! The parameter reference, generated from the parameter declarations: the
//! commented scene printed by `firehair scene` and the README's tables.
//!
//! ```
//! let text = firehair::scene::reference::commented_scene(&firehair::scene::Scene::builtin());
//! assert!(text.contains("[pyro]"));
//! ```

use super::Scene;

/// The scene as TOML with every parameter commented: meaning, unit, allowed range.
pub fn commented_scene(scene: &Scene) -> String {
    let mut out = String::from(
        "# firehair scene: every parameter with its meaning, unit and allowed range.\n\
         # Missing keys take their defaults; unknown keys are errors.\n",
    );
    for (name, doc, specs) in Scene::reference() {
        out.push('\n');
        for line in doc.lines().filter(|l| !l.trim().is_empty()) {
            out.push_str(&format!("#{line}\n"));
        }
        out.push_str(&format!("[{name}]\n"));
        for s in specs {
            let unit = if s.unit.is_empty() {
                String::new()
            } else {
                format!(" [{}]", s.unit)
            };
            out.push_str(&format!(
                "# {}{unit} ({}; default {})\n",
                s.doc,
                s.allowed(),
                s.default
            ));
            let value = scene
                .get(name, s.key)
                .map(|v| v.to_string())
                .unwrap_or_default();
            out.push_str(&format!("{} = {value}\n", s.key));
        }
    }
    out
}

/// The parameter reference as Markdown tables, one per section.
pub fn markdown() -> String {
    let mut out = String::new();
    for (name, doc, specs) in Scene::reference() {
        out.push_str(&format!("### `[{name}]`\n\n{}\n\n", doc.trim()));
        out.push_str("| key | default | unit | allowed | meaning |\n|---|---|---|---|---|\n");
        for s in specs {
            out.push_str(&format!(
                "| `{}` | `{}` | {} | {} | {} |\n",
                s.key,
                s.default.replace('|', "\\|"),
                s.unit,
                s.allowed().replace('|', "\\|"),
                s.doc.replace('|', "\\|")
            ));
        }
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn commented_scene_parses_back_to_the_same_scene() {
        let scene = Scene::builtin();
        let text = commented_scene(&scene);
        let back = Scene::from_str(&text, "commented").unwrap();
        assert_eq!(back, scene);
    }
}
