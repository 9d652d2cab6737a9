//! Scenario composition: a file that says `extends = "base.toml"` is the
//! base scenario with the file's own keys laid over it.
//!
//! * `extends` is a path relative to the extending file; the base may extend
//!   another file in turn (a cycle is an error at `extends`).
//! * Tables merge key by key, recursively; any other value (a number, a
//!   string, an array) replaces the inherited one whole.
//! * `controllers` merge by `name`: a controller whose name the base has is
//!   merged into that controller, key by key; a new name is appended.
//! * A table that selects a variant is replaced whole when the file selects
//!   a different one: `kind` or `method` changes (`controllers[i]`,
//!   `integrator`, `init`, …), or the one key of an externally tagged table
//!   changes (`[plant.model.chain]` over `[plant.model.two_link]`; the list
//!   is [`VARIANT_TABLES`]). Selecting the same variant merges its keys.
//!
//! Every key of the composed scenario remembers the file and the key path
//! in that file that set it, so a parse or check error names the file to
//! edit and the key as written there (with its line and column for parse
//! errors), and says which file extended it.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use toml::{Table, Value};

use super::parse::{entries, key_path_at_exact, line_column, parse_error};
use super::{Scenario, ScenarioSpec, file_dir, with_urdf_dir};
use crate::SimError;

/// Tables of the schema that hold an externally tagged enum (their one key
/// names the variant); `[]` stands for any index of `controllers`.
pub(super) const VARIANT_TABLES: &[&str] = &[
    "plant.model",
    "plant.friction",
    "plant.disturbance",
    "reference",
    "controllers[].approximator",
    "controllers[].options.robust",
    "controllers[].options.leakage",
    "faults.controller_friction",
];

/// Keys that select the variant of an internally tagged table.
const TAG_KEYS: &[&str] = &["kind", "method"];

/// Does the text declare `extends` at its top level? (`false` for text that
/// is not TOML at all: the plain parser reports that.)
pub(super) fn has_extends(text: &str) -> bool {
    text.parse::<Table>()
        .is_ok_and(|t| t.contains_key("extends"))
}

/// One file read while composing.
#[derive(Debug)]
struct Source {
    path: PathBuf,
    text: String,
}

/// Where a key of the composed scenario was written.
#[derive(Debug, Clone)]
struct Origin {
    /// Index into [`Composed::sources`].
    source: usize,
    /// The key path as written in that file.
    key: String,
}

/// A scenario file with everything it extends merged in, not yet checked.
#[derive(Debug)]
pub(super) struct Composed {
    table: Table,
    /// The files read; the first is the one loaded.
    sources: Vec<Source>,
    /// Key path in the composed table → where it was set.
    origins: BTreeMap<String, Origin>,
}

impl Composed {
    /// Reads `path` (whose text is `text`) and every file it extends.
    pub(super) fn load(path: &Path, text: String) -> Result<Self, SimError> {
        let mut composed = Self {
            table: Table::new(),
            sources: Vec::new(),
            origins: BTreeMap::new(),
        };
        let canonical = path.canonicalize().map_err(|e| SimError::input(path, e))?;
        let mut stack = vec![canonical];
        let (table, origins) = composed.read(path, text, &mut stack)?;
        composed.table = table;
        composed.origins = origins;
        Ok(composed)
    }

    /// Parses and checks the composed scenario; errors name the file and
    /// key that set the offending value.
    ///
    /// A relative `plant.model.urdf.path` is read from the directory of the
    /// file that set it.
    pub(super) fn scenario(&self) -> Result<Scenario, SimError> {
        let text = toml::to_string(&self.table)?;
        let urdf_dir = self
            .origins
            .get("plant.model.urdf.path")
            .map(|o| file_dir(&self.sources[o.source].path));
        let spec: ScenarioSpec = with_urdf_dir(urdf_dir, || toml::from_str(&text))
            .map_err(|e| self.relocate(parse_error(&text, &e)))?;
        Scenario::new(spec).map_err(|e| self.relocate(e))
    }

    /// Reads one file: its table with `extends` resolved, and the origin of
    /// every key in it.
    fn read(
        &mut self,
        path: &Path,
        text: String,
        stack: &mut Vec<PathBuf>,
    ) -> Result<(Table, BTreeMap<String, Origin>), SimError> {
        let mut table: Table = text
            .parse()
            .map_err(|e| parse_error(&text, &e).in_file(path))?;
        let source = self.sources.len();
        self.sources.push(Source {
            path: path.to_path_buf(),
            text,
        });
        let invalid = |reason: String| SimError::invalid("extends", reason).in_file(path);
        let mut origins = BTreeMap::new();
        let Some(extends) = table.remove("extends") else {
            record(&Value::Table(table.clone()), "", "", source, &mut origins);
            origins.remove("");
            return Ok((table, origins));
        };
        let Value::String(relative) = extends else {
            return Err(invalid(format!(
                "must be the path of a scenario file (a string), got {}",
                extends.type_str()
            )));
        };
        let base_path = relative_to(path, &relative);
        let base_text = std::fs::read_to_string(&base_path).map_err(|e| {
            invalid(format!(
                "cannot read `{}` (relative to this file): {e}",
                base_path.display()
            ))
        })?;
        let canonical = base_path
            .canonicalize()
            .map_err(|e| invalid(format!("cannot resolve `{}`: {e}", base_path.display())))?;
        if let Some(at) = stack.iter().position(|p| *p == canonical) {
            let cycle: Vec<String> = stack[at..]
                .iter()
                .chain(std::iter::once(&canonical))
                .map(|p| p.display().to_string())
                .collect();
            return Err(invalid(format!(
                "scenarios extend each other in a cycle: {}",
                cycle.join(" → ")
            )));
        }
        stack.push(canonical);
        let (mut base, mut origins) = self.read(&base_path, base_text, stack)?;
        stack.pop();
        let keys: Vec<String> = table.keys().cloned().collect();
        for key in keys {
            let value = table.remove(&key).expect("key listed above");
            let at = Place {
                merged: key.clone(),
                own: key.clone(),
                schema: key.clone(),
            };
            merge_entry(&mut base, key, value, &at, source, &mut origins)
                .map_err(|e| e.in_file(path))?;
        }
        Ok((base, origins))
    }

    /// The same error, naming the file and key path that set the value it
    /// is about.
    fn relocate(&self, e: SimError) -> SimError {
        let root = &self.sources[0].path;
        match e {
            SimError::ScenarioParse {
                key: Some(key),
                message,
                urdf,
                ..
            } => {
                let (source, own) = self.origin_of(&key);
                let src = &self.sources[source];
                let (line, column) = entries(&src.text)
                    .and_then(|all| key_path_at_exact(&all, &own))
                    .map_or((0, 0), |offset| line_column(&src.text, offset));
                SimError::ScenarioParse {
                    file: Some(src.path.clone()),
                    key: Some(own),
                    line,
                    column,
                    message: message + &self.via(source),
                    urdf,
                }
            }
            SimError::ScenarioParse { .. } => e.in_file(root),
            SimError::InvalidScenario { key, reason, .. } => {
                let (source, own) = self.origin_of(&key);
                SimError::InvalidScenario {
                    file: Some(self.sources[source].path.clone()),
                    key: own,
                    reason: reason + &self.via(source),
                }
            }
            other => other,
        }
    }

    /// `" (in a scenario that `ROOT` extends)"` for a key set in a base file.
    fn via(&self, source: usize) -> String {
        if source == 0 {
            String::new()
        } else {
            format!(
                " (inherited by `{}` through `extends`)",
                self.sources[0].path.display()
            )
        }
    }

    /// The file and own key path of the deepest recorded key that is `key`
    /// or contains it, with the rest of `key` appended.
    fn origin_of(&self, key: &str) -> (usize, String) {
        let mut prefix = key;
        loop {
            if let Some(origin) = self.origins.get(prefix) {
                return (
                    origin.source,
                    format!("{}{}", origin.key, &key[prefix.len()..]),
                );
            }
            match prefix.rfind(['.', '[']) {
                Some(cut) => prefix = &prefix[..cut],
                None => return (0, key.to_owned()),
            }
        }
    }
}

/// `relative` read from the directory of the file `path`.
fn relative_to(path: &Path, relative: &str) -> PathBuf {
    file_dir(path).join(relative)
}

/// A key's path in the composed table, in the file that sets it, and in
/// the schema (`controllers[]` for any controller).
struct Place {
    merged: String,
    own: String,
    schema: String,
}

impl Place {
    fn child(&self, key: &str) -> Place {
        Place {
            merged: format!("{}.{key}", self.merged),
            own: format!("{}.{key}", self.own),
            schema: format!("{}.{key}", self.schema),
        }
    }
}

/// Lays `value` (at `at` in the extending file) over `base[key]`.
fn merge_entry(
    base: &mut Table,
    key: String,
    value: Value,
    at: &Place,
    source: usize,
    origins: &mut BTreeMap<String, Origin>,
) -> Result<(), SimError> {
    match (base.get_mut(&key), value) {
        (Some(Value::Table(inherited)), Value::Table(own))
            if !selects_other_variant(&at.schema, inherited, &own) =>
        {
            for (k, v) in own {
                merge_entry(inherited, k.clone(), v, &at.child(&k), source, origins)?;
            }
            Ok(())
        }
        (Some(Value::Array(inherited)), Value::Array(own)) if at.schema == "controllers" => {
            merge_controllers(inherited, own, at, source, origins)
        }
        (_, value) => {
            forget(origins, &at.merged);
            record(&value, &at.merged, &at.own, source, origins);
            base.insert(key, value);
            Ok(())
        }
    }
}

/// Merges the extending file's controllers into the inherited ones by name.
fn merge_controllers(
    inherited: &mut Vec<Value>,
    own: Vec<Value>,
    at: &Place,
    source: usize,
    origins: &mut BTreeMap<String, Origin>,
) -> Result<(), SimError> {
    for (i, controller) in own.into_iter().enumerate() {
        let own_key = format!("{}[{i}]", at.own);
        let name = controller
            .get("name")
            .and_then(Value::as_str)
            .map(str::to_owned)
            .ok_or_else(|| {
                SimError::invalid(
                    format!("{own_key}.name"),
                    "a controller of a scenario that extends another needs a name: \
                     controllers merge with the inherited ones by name",
                )
            })?;
        let found = inherited
            .iter()
            .position(|c| c.get("name").and_then(Value::as_str) == Some(&name));
        let index = found.unwrap_or(inherited.len());
        let place = Place {
            merged: format!("{}[{index}]", at.merged),
            own: own_key,
            schema: format!("{}[]", at.schema),
        };
        match (found.map(|j| &mut inherited[j]), controller) {
            (Some(Value::Table(inherited)), Value::Table(own))
                if !selects_other_variant(&place.schema, inherited, &own) =>
            {
                for (k, v) in own {
                    merge_entry(inherited, k.clone(), v, &place.child(&k), source, origins)?;
                }
            }
            (slot, controller) => {
                forget(origins, &place.merged);
                record(&controller, &place.merged, &place.own, source, origins);
                match slot {
                    Some(slot) => *slot = controller,
                    None => inherited.push(controller),
                }
            }
        }
    }
    Ok(())
}

/// Does `own` select a different variant from `inherited` (so that it
/// replaces it whole)?
fn selects_other_variant(schema: &str, inherited: &Table, own: &Table) -> bool {
    let tag_changes = TAG_KEYS.iter().any(|tag| {
        own.get(*tag)
            .is_some_and(|v| inherited.get(*tag) != Some(v))
    });
    let variant_changes = VARIANT_TABLES.contains(&schema)
        && own.len() == 1
        && own.keys().next() != inherited.keys().next();
    tag_changes || variant_changes
}

/// Records `value` and everything under it as set at `own` in `source`.
fn record(
    value: &Value,
    merged: &str,
    own: &str,
    source: usize,
    origins: &mut BTreeMap<String, Origin>,
) {
    origins.insert(
        merged.to_owned(),
        Origin {
            source,
            key: own.to_owned(),
        },
    );
    let join = |prefix: &str, k: &str| {
        if prefix.is_empty() {
            k.to_owned()
        } else {
            format!("{prefix}.{k}")
        }
    };
    match value {
        Value::Table(t) => {
            for (k, v) in t {
                record(v, &join(merged, k), &join(own, k), source, origins);
            }
        }
        Value::Array(a) => {
            for (i, v) in a.iter().enumerate() {
                record(
                    v,
                    &format!("{merged}[{i}]"),
                    &format!("{own}[{i}]"),
                    source,
                    origins,
                );
            }
        }
        _ => {}
    }
}

/// Forgets the origins of `merged` and everything under it.
fn forget(origins: &mut BTreeMap<String, Origin>, merged: &str) {
    origins.retain(|k, _| {
        !(k == merged
            || k.strip_prefix(merged)
                .is_some_and(|rest| rest.starts_with(['.', '['])))
    });
}

#[cfg(test)]
/// The keys of the scenario file at `path` whose values equal what it
/// inherits through `extends` (controllers matched by name): keys it could
/// leave out. Empty for a file that extends nothing.
pub(super) fn redundant_keys(path: &Path) -> Result<Vec<String>, SimError> {
    let text = std::fs::read_to_string(path).map_err(|e| SimError::input(path, e))?;
    let mut own: Table = text
        .parse()
        .map_err(|e| parse_error(&text, &e).in_file(path))?;
    let Some(Value::String(relative)) = own.remove("extends") else {
        return Ok(Vec::new());
    };
    let base_path = relative_to(path, &relative);
    let base_text =
        std::fs::read_to_string(&base_path).map_err(|e| SimError::input(&base_path, e))?;
    let base = Composed::load(&base_path, base_text)?.table;
    let mut out = Vec::new();
    same_keys(&base, &own, "", &mut out);
    Ok(out)
}

#[cfg(test)]
fn same_keys(base: &Table, own: &Table, prefix: &str, out: &mut Vec<String>) {
    for (k, v) in own {
        let path = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match (base.get(k), v) {
            (Some(Value::Table(b)), Value::Table(o)) => same_keys(b, o, &path, out),
            (Some(Value::Array(b)), Value::Array(o)) if path == "controllers" => {
                for (i, c) in o.iter().enumerate() {
                    let name = c.get("name").and_then(Value::as_str);
                    let inherited = b
                        .iter()
                        .find(|x| name.is_some() && x.get("name").and_then(Value::as_str) == name);
                    if let (Some(Value::Table(b)), Value::Table(o)) = (inherited, c) {
                        let mut o = o.clone();
                        o.remove("name");
                        same_keys(b, &o, &format!("{path}[{i}]"), out);
                    }
                }
            }
            (Some(b), o) if b == o => out.push(path),
            _ => {}
        }
    }
}
