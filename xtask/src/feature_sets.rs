//! A test that `cargo xtask` and `cargo test --workspace` resolve the same
//! features for every dependency they share (see the feature-unification
//! block of `xtask/Cargo.toml`), so that the README's second command reuses
//! the first one's build.

mod tests {
    use std::collections::{BTreeMap, BTreeSet};
    use std::process::Command;

    /// `package version` → the set of `{p} {f}` lines `cargo tree` prints.
    fn features(args: &[&str]) -> BTreeMap<String, BTreeSet<String>> {
        let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_owned());
        let out = Command::new(cargo)
            .current_dir(crate::project_root())
            .args(["tree", "--offline", "--prefix", "none", "-f", "{p} {f}"])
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

    /// The shared dependencies whose features differ.
    fn drift(
        xtask: &BTreeMap<String, BTreeSet<String>>,
        tests: &BTreeMap<String, BTreeSet<String>>,
    ) -> Vec<String> {
        xtask
            .iter()
            .filter(|(k, v)| tests.get(*k).is_some_and(|w| w != *v))
            .map(|(k, v)| format!("{k}: xtask {v:?}, tests {:?}", tests[k]))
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
        let d = drift(&xtask, &tests);
        assert!(
            d.is_empty(),
            "enable these features in xtask/Cargo.toml's unification block:\n{}",
            d.join("\n")
        );
    }

    #[test]
    fn the_drift_check_sees_a_missing_feature() {
        let a = parse("serde v1.0.0 default,std\nsim v0.1.0 (/w/sim) \n");
        let b =
            parse("serde v1.0.0 alloc,default,std\nsim v0.1.0 (/w/sim)  (*)\ncriterion v0.8.2 \n");
        assert_eq!(drift(&a, &b).len(), 1);
        assert!(drift(&b, &b).is_empty());
    }
}
