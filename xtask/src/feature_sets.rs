//! Tests that `cargo xtask` and `cargo test --workspace` resolve the same
//! features for every dependency they share (see the feature-unification
//! block of `xtask/Cargo.toml`), so that the README's second command reuses
//! the first one's build; and that the Python module (`crates/python`, its
//! own workspace and `Cargo.lock`) resolves the same versions, features and
//! dev-profile settings as the test build for every registry crate they
//! share, so that `maturin develop --target-dir target` reuses those too
//! (`crates/python/README.md`, "Build time").

mod tests {
    use std::collections::{BTreeMap, BTreeSet};
    use std::process::Command;

    /// `package version` → the set of `{p} {f}` lines `cargo tree` prints.
    fn features(args: &[&str]) -> BTreeMap<String, BTreeSet<String>> {
        tree(&["--offline"], args)
    }

    /// The Python module's graph. Not `--offline`: on a machine that has
    /// built only the workspace, cargo first downloads PyO3 and numpy
    /// (which the module's build needs next anyway); `--locked` keeps its
    /// `Cargo.lock` as it is.
    fn python_features() -> BTreeMap<String, BTreeSet<String>> {
        tree(
            &["--locked"],
            &[
                "--manifest-path",
                "crates/python/Cargo.toml",
                "-e",
                "normal,build",
            ],
        )
    }

    fn tree(mode: &[&str], args: &[&str]) -> BTreeMap<String, BTreeSet<String>> {
        let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_owned());
        let out = Command::new(cargo)
            .current_dir(crate::project_root())
            .arg("tree")
            .args(mode)
            .args(["--prefix", "none", "-f", "{p} {f}"])
            .args(args)
            .output()
            .expect("cargo tree runs");
        assert!(
            out.status.success(),
            "cargo tree {args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        parse(&String::from_utf8_lossy(&out.stdout))
    }

    fn parse(tree: &str) -> BTreeMap<String, BTreeSet<String>> {
        let mut map: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
        for line in tree.lines() {
            let line = line.trim_end_matches(" (*)").trim();
            let mut parts = line.split_whitespace();
            let (Some(name), Some(version)) = (parts.next(), parts.next()) else {
                continue;
            };
            map.entry(format!("{name} {version}"))
                .or_default()
                .insert(line.to_owned());
        }
        map
    }

    /// The shared dependencies whose features differ between the graph
    /// called `label` and the test build's.
    fn drift(
        label: &str,
        other: &BTreeMap<String, BTreeSet<String>>,
        tests: &BTreeMap<String, BTreeSet<String>>,
    ) -> Vec<String> {
        other
            .iter()
            .filter(|(k, v)| tests.get(*k).is_some_and(|w| w != *v))
            .map(|(k, v)| format!("{k}: {label} {v:?}, tests {:?}", tests[k]))
            .collect()
    }

    #[test]
    fn xtask_and_the_test_build_resolve_the_same_features() {
        let xtask = features(&["-p", "xtask", "-e", "normal,build"]);
        let tests = features(&["--workspace", "-e", "normal,build,dev"]);
        let has = |m: &BTreeMap<String, BTreeSet<String>>, name: &str| {
            m.keys().any(|k| k.starts_with(&format!("{name} v")))
        };
        assert!(has(&xtask, "sim") && !has(&xtask, "criterion") && has(&tests, "criterion"));
        let d = drift("xtask", &xtask, &tests);
        assert!(
            d.is_empty(),
            "enable these features in xtask/Cargo.toml's unification block:\n{}",
            d.join("\n")
        );
    }

    /// Shared package names with a version in the Python graph that the
    /// test build does not have (the two `Cargo.lock` files disagree).
    fn version_drift(
        python: &BTreeMap<String, BTreeSet<String>>,
        tests: &BTreeMap<String, BTreeSet<String>>,
    ) -> Vec<String> {
        let versions = |m: &BTreeMap<String, BTreeSet<String>>| {
            let mut v: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
            for k in m.keys() {
                let (name, version) = k.split_once(' ').unwrap_or((k, ""));
                v.entry(name.to_owned())
                    .or_default()
                    .insert(version.to_owned());
            }
            v
        };
        let (p, t) = (versions(python), versions(tests));
        p.iter()
            .filter(|(name, v)| t.get(*name).is_some_and(|w| !v.is_subset(w)))
            .map(|(name, v)| format!("{name}: python {v:?}, tests {:?}", t[name]))
            .collect()
    }

    /// The dev-profile settings a package is compiled with: the profile's
    /// own keys, and for a package outside the workspace those of the `"*"`
    /// entry and then of its own `[profile.dev.package]` entry on top.
    fn dev_settings(manifest: &toml::Table, name: &str, member: bool) -> toml::Table {
        let dev = manifest
            .get("profile")
            .and_then(|p| p.get("dev"))
            .and_then(toml::Value::as_table)
            .cloned()
            .unwrap_or_default();
        let entry = |key: &str| {
            dev.get("package")
                .and_then(|p| p.get(key))
                .and_then(toml::Value::as_table)
                .cloned()
                .unwrap_or_default()
        };
        let mut settings: toml::Table = dev
            .iter()
            .filter(|(k, _)| *k != "package")
            .map(|(k, v)| (k.clone(), v.clone()))
            .collect();
        if !member {
            settings.extend(entry("*"));
        }
        settings.extend(entry(name));
        settings
    }

    /// Shared packages compiled with other dev-profile settings. `path`:
    /// the packages that are path dependencies (the workspace's members,
    /// outside the Python crate's workspace).
    fn profile_drift(
        root: &toml::Table,
        python: &toml::Table,
        shared: &BTreeSet<String>,
        path: &BTreeSet<String>,
    ) -> Vec<String> {
        shared
            .iter()
            .filter_map(|name| {
                let r = dev_settings(root, name, path.contains(name));
                let p = dev_settings(python, name, false);
                let show = |t: &toml::Table| {
                    let kv: Vec<String> = t.iter().map(|(k, v)| format!("{k} = {v}")).collect();
                    format!("{{ {} }}", kv.join(", "))
                };
                (r != p).then(|| format!("{name}: root {}, python {}", show(&r), show(&p)))
            })
            .collect()
    }

    fn manifest(path: &str) -> toml::Table {
        let text = std::fs::read_to_string(crate::project_root().join(path)).expect("manifest");
        toml::from_str(&text).expect("manifest parses")
    }

    #[test]
    fn the_python_module_and_the_test_build_resolve_the_same_crates() {
        let python = python_features();
        let tests = features(&["--workspace", "-e", "normal,build,dev"]);
        let name = |k: &String| k.split(' ').next().unwrap_or_default().to_owned();
        assert!(python.keys().any(|k| k.starts_with("pyo3 v")));
        assert!(python.keys().any(|k| k.starts_with("sim v")));
        let v = version_drift(&python, &tests);
        assert!(
            v.is_empty(),
            "crates/python/Cargo.lock resolves other versions than Cargo.lock:\n{}",
            v.join("\n")
        );
        // The workspace's own crates are compiled again in any case (cargo
        // hashes a path package's location relative to the workspace root),
        // but their dependencies' features must agree.
        let d = drift("python", &python, &tests);
        assert!(
            d.is_empty(),
            "features differ between the Python module and the test build: enable \
             them in crates/python/Cargo.toml (features only the test build has) or \
             in xtask/Cargo.toml's unification block (features only the module has):\n{}",
            d.join("\n")
        );
        let shared: BTreeSet<String> = python
            .keys()
            .filter(|k| tests.contains_key(*k))
            .map(name)
            .collect();
        let path: BTreeSet<String> = tests
            .iter()
            .filter(|(_, lines)| {
                lines
                    .iter()
                    .any(|l| l.contains(" (/") || l.contains(" (\\"))
            })
            .map(|(k, _)| name(k))
            .collect();
        let p = profile_drift(
            &manifest("Cargo.toml"),
            &manifest("crates/python/Cargo.toml"),
            &shared,
            &path,
        );
        assert!(
            p.is_empty(),
            "restate the root's dev profile in crates/python/Cargo.toml:\n{}",
            p.join("\n")
        );
    }

    #[test]
    fn the_python_checks_see_a_version_and_a_profile_difference() {
        let a = parse("serde v1.0.230 default\nsyn v3.0.10 full\n");
        let b = parse("serde v1.0.231 default\nsyn v3.0.10 full\nsyn v2.0.1 full\n");
        assert_eq!(version_drift(&a, &b).len(), 1);
        assert!(version_drift(&a, &a).is_empty());
        let root: toml::Table = toml::from_str(
            "[profile.dev]\nopt-level = 1\n[profile.dev.package]\n\"*\" = { opt-level = 3 }\n\
             syn = { opt-level = 0 }\n",
        )
        .unwrap();
        let python: toml::Table = toml::from_str(
            "[profile.dev]\nopt-level = 1\n[profile.dev.package]\n\"*\" = { opt-level = 3 }\n",
        )
        .unwrap();
        let shared = ["serde", "sim", "syn"].map(str::to_owned).into();
        let path = ["sim".to_owned()].into();
        // syn lacks its entry; sim, a member at level 1, gets "*"'s 3.
        assert_eq!(profile_drift(&root, &python, &shared, &path).len(), 2);
        assert!(profile_drift(&root, &root, &shared, &BTreeSet::new()).is_empty());
    }

    #[test]
    fn the_drift_check_sees_a_missing_feature() {
        let a = parse("serde v1.0.0 default,std\nsim v0.1.0 (/w/sim) \n");
        let b =
            parse("serde v1.0.0 alloc,default,std\nsim v0.1.0 (/w/sim)  (*)\ncriterion v0.8.2 \n");
        assert_eq!(drift("a", &a, &b).len(), 1);
        assert!(drift("b", &b, &b).is_empty());
    }
}
