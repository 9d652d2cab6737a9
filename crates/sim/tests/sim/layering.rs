//! The library's layers import only downwards: `engine` (the sample loop,
//! plant, trace, metrics) knows nothing above it, `spec` (scenario tables
//! and their checks) builds on `engine`'s types, `build` (the one
//! construction of a run) on both, `plot` (figures) and `io` (files) on
//! everything below. `error` and `atomic` (atomic file writing) are shared
//! by all. The checker reads the
//! sources; `a_checker_that_sees_an_upward_import_fails` shows that it
//! flags one.

use std::path::{Path, PathBuf};

/// The layers, bottom first.
const LAYERS: &[&str] = &["error", "atomic", "engine", "spec", "build", "plot", "io"];

fn layer_of(module: &str) -> Option<usize> {
    LAYERS.iter().position(|l| *l == module)
}

/// Every `crate::MODULE` a source mentions (in `use` lines, paths and doc
/// links alike), with its line number.
fn crate_paths(source: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    for (i, line) in source.lines().enumerate() {
        let mut rest = line;
        while let Some(p) = rest.find("crate::") {
            let after = &rest[p + "crate::".len()..];
            let name: String = after
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                .collect();
            // `use crate::{a, b}` names several modules.
            if name.is_empty() && after.starts_with('{') {
                let inner = &after[1..after.find('}').unwrap_or(after.len())];
                for part in inner.split(',') {
                    let m: String = part
                        .trim()
                        .chars()
                        .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                        .collect();
                    out.push((i + 1, m));
                }
            } else {
                out.push((i + 1, name));
            }
            rest = after;
        }
    }
    out
}

/// The upward imports of a file of layer `own`: `(line, module)`. A path
/// to an item re-exported at the crate root (`crate::SimError`) counts as
/// the `error` layer when it is the error type, and is flagged otherwise
/// (root re-exports hide which layer an item comes from).
fn upward(own: usize, source: &str) -> Vec<(usize, String)> {
    crate_paths(source)
        .into_iter()
        .filter(|(_, m)| {
            let layer = match m.as_str() {
                "SimError" | "ErrorKind" => Some(0),
                other => layer_of(other),
            };
            match layer {
                Some(l) => l > own,
                None => true,
            }
        })
        .collect()
}

fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            sources(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

#[test]
fn every_layer_imports_only_the_layers_below_it() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    sources(&src, &mut files);
    files.sort();
    let mut checked = 0;
    let mut bad = Vec::new();
    for f in &files {
        let rel = f.strip_prefix(&src).unwrap();
        let top = rel
            .components()
            .next()
            .unwrap()
            .as_os_str()
            .to_string_lossy();
        let module = top.trim_end_matches(".rs");
        if module == "lib" {
            continue;
        }
        let own = layer_of(module).unwrap_or_else(|| panic!("{} is in no layer", rel.display()));
        let text = std::fs::read_to_string(f).unwrap();
        for (line, m) in upward(own, &text) {
            bad.push(format!("{}:{line}: crate::{m}", rel.display()));
        }
        checked += 1;
    }
    assert!(checked >= 20, "only {checked} files found");
    assert!(bad.is_empty(), "upward imports:\n{}", bad.join("\n"));
}

#[test]
fn a_checker_that_sees_an_upward_import_fails() {
    let engine = layer_of("engine").unwrap();
    let src = "use crate::SimError;\nuse crate::spec::Scenario;\nuse crate::{engine, build};\n/// [`crate::Experiment`]\n";
    assert_eq!(
        upward(engine, src),
        [
            (2, "spec".to_owned()),
            (3, "build".to_owned()),
            (4, "Experiment".to_owned())
        ]
    );
    assert!(upward(layer_of("io").unwrap(), "use crate::plot::boxplot;").is_empty());
    assert_eq!(
        upward(layer_of("plot").unwrap(), "use crate::io::write_json;"),
        [(1, "io".to_owned())]
    );
}
