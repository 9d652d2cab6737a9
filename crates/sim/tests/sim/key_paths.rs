//! Every value of every shipped scenario, replaced by one of the wrong type,
//! is rejected with exactly its own dotted key path: no error names only
//! the enclosing table.

use std::path::Path;

use sim::{Scenario, SimError};

/// `(path, byte span)` of every scalar value of a TOML document.
fn leaves(text: &str) -> Vec<(String, std::ops::Range<usize>, bool)> {
    fn table(
        t: &toml::de::DeTable<'_>,
        prefix: &str,
        out: &mut Vec<(String, std::ops::Range<usize>, bool)>,
    ) {
        for (k, v) in t.iter() {
            let path = if prefix.is_empty() {
                k.get_ref().to_string()
            } else {
                format!("{prefix}.{}", k.get_ref())
            };
            value(v, &path, out);
        }
    }
    fn value(
        v: &toml::Spanned<toml::de::DeValue<'_>>,
        path: &str,
        out: &mut Vec<(String, std::ops::Range<usize>, bool)>,
    ) {
        use toml::de::DeValue;
        match v.get_ref() {
            DeValue::Table(t) => table(t, path, out),
            DeValue::Array(a) => {
                for (i, item) in a.iter().enumerate() {
                    value(item, &format!("{path}[{i}]"), out);
                }
            }
            DeValue::String(_) => out.push((path.to_owned(), v.span(), true)),
            _ => out.push((path.to_owned(), v.span(), false)),
        }
    }
    let doc = toml::de::DeTable::parse(text).expect("shipped scenarios are TOML");
    let mut out = Vec::new();
    table(doc.get_ref(), "", &mut out);
    out
}

/// `text` with a relative `path = "…"` (a URDF file, relative to the
/// scenario file `f`) made absolute, for [`Scenario::from_toml_str`], which
/// reads it from the current directory.
fn urdf_paths_from(f: &Path, text: &str) -> String {
    let dir = f.parent().unwrap();
    text.lines()
        .map(|line| match line.strip_prefix("path = \"") {
            Some(rest) if !rest.starts_with('/') => {
                format!("path = \"{}/{rest}", dir.display())
            }
            _ => line.to_owned(),
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// Parses `text`, the content of the shipped file `f` (edited): from text,
/// or, for a file that extends another, as a file beside a copy of its base.
fn parse(f: &Path, text: &str) -> Result<Scenario, SimError> {
    if !text.contains("\nextends = ") {
        return Scenario::from_toml_str(&urdf_paths_from(f, text));
    }
    let dir = std::env::temp_dir().join(format!(
        "sim-key-paths-{}-{:?}",
        std::process::id(),
        std::thread::current().id()
    ));
    std::fs::create_dir_all(&dir).unwrap();
    // The base the file names (shipped files extend a sibling), with its
    // URDF path made absolute so that the copy still finds the robot.
    // (An edit of the `extends` value itself names no file to copy.)
    let base = text
        .lines()
        .find_map(|l| l.strip_prefix("extends = \""))
        .and_then(|rest| rest.split('"').next());
    if let Some(base) = base.filter(|b| f.with_file_name(b).is_file()) {
        let base_path = f.with_file_name(base);
        let base_text = std::fs::read_to_string(&base_path).unwrap();
        std::fs::write(dir.join(base), urdf_paths_from(&base_path, &base_text)).unwrap();
    }
    let file = dir.join(f.file_name().unwrap());
    std::fs::write(&file, text).unwrap();
    let result = Scenario::load(&file);
    // An error names the edited file (the key is written there), never
    // the base.
    if let Err(
        SimError::ScenarioParse { file: named, .. } | SimError::InvalidScenario { file: named, .. },
    ) = &result
    {
        assert_eq!(named.as_deref(), Some(&*file), "{result:?}");
    }
    result
}

#[test]
fn a_wrong_type_anywhere_names_its_exact_key() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 2);
    let mut checked = 0;
    let mut wrong = Vec::new();
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        parse(f, &text).unwrap();
        for (path, span, is_str) in leaves(&text) {
            let bad = if is_str { "1.5" } else { "\"x\"" };
            let edited = format!("{}{bad}{}", &text[..span.start], &text[span.end..]);
            checked += 1;
            match parse(f, &edited) {
                Err(SimError::ScenarioParse { key: Some(k), .. }) if k == path => {}
                // `extends` and the `name` by which an extending file's
                // controllers merge are read before the scenario's types.
                Err(SimError::InvalidScenario { key: k, .. })
                    if k == path
                        && (k == "extends"
                            || (k.starts_with("controllers[") && k.ends_with("].name"))) => {}
                other => wrong.push(format!(
                    "{}: {path} = {bad}: {}",
                    f.file_name().unwrap().to_string_lossy(),
                    match other {
                        Ok(_) => "accepted".to_owned(),
                        Err(e) => e.to_string(),
                    }
                )),
            }
        }
    }
    assert!(checked > 100, "{checked}");
    assert!(
        wrong.is_empty(),
        "{} of {checked}:\n{}",
        wrong.len(),
        wrong.join("\n")
    );
}

#[test]
fn a_non_finite_number_anywhere_is_rejected_at_its_exact_key() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let mut wrong = Vec::new();
    let mut checked = 0;
    for f in std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().path()) {
        if f.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let text = std::fs::read_to_string(&f).unwrap();
        for (path, span, is_str) in leaves(&text) {
            // Only floating-point values (integers cannot be NaN).
            if is_str || !text[span.clone()].contains(['.', 'e']) {
                continue;
            }
            let edited = format!("{}nan{}", &text[..span.start], &text[span.end..]);
            checked += 1;
            match parse(&f, &edited) {
                Err(SimError::ScenarioParse { key: Some(k), .. })
                | Err(SimError::InvalidScenario { key: k, .. })
                    if k == path => {}
                other => wrong.push(format!(
                    "{}: {path} = nan: {}",
                    f.file_name().unwrap().to_string_lossy(),
                    match other {
                        Ok(_) => "accepted".to_owned(),
                        Err(e) => e.to_string(),
                    }
                )),
            }
        }
    }
    assert!(checked > 50, "{checked}");
    assert!(
        wrong.is_empty(),
        "{} of {checked}:\n{}",
        wrong.len(),
        wrong.join("\n")
    );
}
