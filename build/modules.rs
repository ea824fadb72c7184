//! Which modules to build: `shaders/modules.txt`, one module per line (name, source,
//! defines). Pure, so that `tests/build_support.rs` checks the parser and the file.

/// The define that makes a module's reals f64.
pub(crate) const F64_DEFINE: &str = "CURVETESS_F64";

/// The stage of a module, from its source's extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Stage {
    /// `.comp`
    Compute,
    /// `.vert`
    Vertex,
    /// `.frag`
    Fragment,
}

/// One line of the file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct ModuleSpec {
    /// The module's name (lower_snake_case).
    pub(crate) name: String,
    /// Its source file, relative to the shader directory.
    pub(crate) source: String,
    pub(crate) stage: Stage,
    /// `(NAME, value)`; `NAME` alone is `(NAME, "1")`.
    pub(crate) defines: Vec<(String, String)>,
}

impl ModuleSpec {
    /// Whether the module's reals are f64.
    pub(crate) fn is_f64(&self) -> bool {
        self.defines.iter().any(|(d, _)| d == F64_DEFINE)
    }
}

fn is_snake(s: &str) -> bool {
    !s.is_empty()
        && s.bytes()
            .all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'_')
        && s.as_bytes()[0].is_ascii_lowercase()
}

fn is_define_name(s: &str) -> bool {
    !s.is_empty()
        && s.bytes()
            .all(|b| b.is_ascii_uppercase() || b.is_ascii_digit() || b == b'_')
        && !s.as_bytes()[0].is_ascii_digit()
}

/// The modules of `text` (the content of `file`, named in errors), checked: names unique
/// and lower_snake_case, known extensions, well-formed defines, f64 modules named `_f64`
/// with an `_f32` twin of the same source.
pub(crate) fn parse(file: &str, text: &str) -> Result<Vec<ModuleSpec>, String> {
    let mut modules: Vec<ModuleSpec> = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let at = |what: String| format!("error: {file}:{}: {what}", n + 1);
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let mut words = line.split_whitespace();
        let name = words.next().expect("a non-empty line has a word");
        let source = words
            .next()
            .ok_or_else(|| at(format!("module `{name}` names no source file")))?;
        if !is_snake(name) {
            return Err(at(format!(
                "module name `{name}` must be lower_snake_case (it names a constant)"
            )));
        }
        if modules.iter().any(|m| m.name == name) {
            return Err(at(format!("module `{name}` is listed twice")));
        }
        let stage = match source.rsplit_once('.').map(|(_, ext)| ext) {
            Some("comp") => Stage::Compute,
            Some("vert") => Stage::Vertex,
            Some("frag") => Stage::Fragment,
            _ => {
                return Err(at(format!(
                    "source `{source}` of `{name}` is not a .comp, .vert or .frag file"
                )));
            }
        };
        let mut defines = Vec::new();
        for d in words {
            let (key, value) = d.split_once('=').unwrap_or((d, "1"));
            if !is_define_name(key) || value.is_empty() {
                return Err(at(format!(
                    "define `{d}` of `{name}` is not NAME or NAME=value"
                )));
            }
            defines.push((key.to_string(), value.to_string()));
        }
        let spec = ModuleSpec {
            name: name.to_string(),
            source: source.to_string(),
            stage,
            defines,
        };
        if spec.is_f64() != name.ends_with("_f64") {
            return Err(at(format!(
                "module `{name}`: a name ends in `_f64` exactly when it defines {F64_DEFINE}"
            )));
        }
        modules.push(spec);
    }
    for m in modules.iter().filter(|m| m.is_f64()) {
        let twin = format!("{}_f32", m.name.trim_end_matches("_f64"));
        if !modules
            .iter()
            .any(|t| t.name == twin && t.source == m.source)
        {
            return Err(format!(
                "error: {file}: module `{}` has no f32 twin `{twin}` of the same source",
                m.name
            ));
        }
    }
    Ok(modules)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_become_modules() {
        let text = "# comment\n\nbezier_f32 bezier.comp\nbezier_f64 bezier.comp CURVETESS_F64 # f64\nadaptive_cubic_f32 adaptive.comp ADAPTIVE_CUBIC=1\nrender_curve_frag render_curve.frag\n";
        let m = parse("m.txt", text).unwrap();
        assert_eq!(m.len(), 4);
        assert_eq!(m[1].name, "bezier_f64");
        assert!(m[1].is_f64() && !m[0].is_f64());
        assert_eq!(
            m[2].defines,
            vec![("ADAPTIVE_CUBIC".to_string(), "1".to_string())]
        );
        assert_eq!(m[3].stage, Stage::Fragment);
    }

    #[test]
    fn bad_lines_are_named() {
        for (text, expected) in [
            ("Bezier bezier.comp", "m.txt:1: module name `Bezier`"),
            (
                "a_f32 a.comp\na_f32 a.comp",
                "m.txt:2: module `a_f32` is listed twice",
            ),
            ("a_f32", "names no source file"),
            ("a_f32 a.glsl", "is not a .comp, .vert or .frag file"),
            ("a_f32 a.comp lower=1", "define `lower=1`"),
            ("a_f32 a.comp X=", "define `X=`"),
            ("a_f32 a.comp CURVETESS_F64", "ends in `_f64` exactly when"),
            ("a_f64 a.comp", "ends in `_f64` exactly when"),
            ("a_f64 a.comp CURVETESS_F64", "has no f32 twin `a_f32`"),
            (
                "a_f32 b.comp\na_f64 a.comp CURVETESS_F64",
                "has no f32 twin",
            ),
        ] {
            let e = parse("m.txt", text).unwrap_err();
            assert!(e.contains(expected), "{text:?}: {e}");
        }
    }
}
