//! `Controller.from_config`: a `[[controllers]]` table of a scenario from
//! Python keyword arguments, parsed and checked by `sim` exactly as a
//! scenario file's table is (the same serde structure, the same checks, the
//! same messages).

use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use sim::Scenario;
use sim::spec::ControllerSpec;

use crate::errors::bad_input;

/// The approximator tags that `kind` accepts as a shorthand for
/// `kind = "neural"` with `approximator = { tag = approximator }`.
const APPROXIMATORS: [&str; 4] = ["tfcmac", "cmac", "rcmac", "rbf"];

/// A Python value as a TOML value; `path` (the dotted key) names it in
/// errors. Numpy arrays and scalars go through their `tolist()`.
pub(crate) fn to_toml(obj: &Bound<'_, PyAny>, path: &str) -> PyResult<toml::Value> {
    if obj.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(obj.extract()?));
    }
    if obj.is_instance_of::<PyInt>() {
        return obj.extract::<i64>().map(toml::Value::Integer).map_err(|_| {
            bad_input(format!(
                "argument `{path}`: the integer {obj} does not fit in 64 bits"
            ))
        });
    }
    if obj.is_instance_of::<PyFloat>() {
        let x: f64 = obj.extract()?;
        if !x.is_finite() {
            return Err(bad_input(format!(
                "argument `{path}`: non-finite value {x}"
            )));
        }
        return Ok(toml::Value::Float(x));
    }
    if obj.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(obj.extract()?));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        return table(d, path).map(toml::Value::Table);
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let items = obj
            .try_iter()?
            .enumerate()
            .map(|(i, item)| to_toml(&item?, &format!("{path}[{i}]")))
            .collect::<PyResult<Vec<_>>>()?;
        return Ok(toml::Value::Array(items));
    }
    let type_name = obj
        .get_type()
        .name()
        .map_or_else(|_| "?".to_owned(), |n| n.to_string());
    let numpy = obj.get_type().module().is_ok_and(|m| m == "numpy");
    if numpy && let Ok(plain) = obj.call_method0("tolist") {
        return to_toml(&plain, path);
    }
    Err(bad_input(format!(
        "argument `{path}`: a value of type {type_name} is not a scenario value \
         (use a number, string, bool, list or dict)"
    )))
}

/// A dict with string keys as a TOML table (`path` prefixes the keys in
/// errors; empty at the top level).
fn table(d: &Bound<'_, PyDict>, path: &str) -> PyResult<toml::Table> {
    let mut t = toml::Table::new();
    for (k, v) in d.iter() {
        let key: String = k.extract().map_err(|_| {
            bad_input(format!(
                "argument `{path}`: keys must be strings, got {k:?}"
            ))
        })?;
        let sub = if path.is_empty() {
            key.clone()
        } else {
            format!("{path}.{key}")
        };
        t.insert(key, to_toml(&v, &sub)?);
    }
    Ok(t)
}

/// Lays `over` onto `base` as a scenario's `extends` does for a controller
/// of the same name: tables merge key by key, other values replace.
fn merge(base: &mut toml::Table, over: toml::Table) {
    for (k, v) in over {
        match (base.get_mut(&k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o),
            (_, v) => {
                base.insert(k, v);
            }
        }
    }
}

/// `scenario` with the controller that `kind`, `name` and `keys` describe.
/// Without `kind`, the keys are laid over the scenario's controller `name`;
/// with it, they are the whole table of a controller that replaces the
/// scenario's controller of that name, or is appended when it has none.
/// Returns the checked scenario and the controller's name.
pub(crate) fn scenario_with(
    scenario: Scenario,
    kind: Option<String>,
    name: Option<String>,
    keys: toml::Table,
) -> Result<(Scenario, String), PyErr> {
    let name = match (name, &kind) {
        (Some(n), _) => n,
        (None, Some(k)) => k.clone(),
        (None, None) => {
            return Err(bad_input(
                "argument `kind`: required unless `name` names a controller of the scenario",
            ));
        }
    };
    let existing = scenario.controllers.iter().position(|c| c.name == name);
    let mut entry = match (existing, &kind) {
        (_, Some(_)) => toml::Table::new(),
        (Some(i), None) => match toml::Value::try_from(&scenario.controllers[i]) {
            Ok(toml::Value::Table(t)) => t,
            _ => {
                return Err(crate::errors::InternalError::new_err(format!(
                    "controller `{name}` does not serialise to a table"
                )));
            }
        },
        (None, None) => {
            return Err(bad_input(format!(
                "argument `kind`: required for a new controller (the scenario has no `{name}`; \
                 it has: {})",
                scenario.controller_names().join(", ")
            )));
        }
    };
    // `name` and `kind` are parameters of `from_config`, so `keys` has neither.
    let mut over = keys;
    over.insert("name".to_owned(), toml::Value::String(name.clone()));
    if let Some(kind) = kind {
        if APPROXIMATORS.contains(&kind.as_str()) {
            over.insert("kind".to_owned(), toml::Value::String("neural".to_owned()));
            let inner = over
                .remove("approximator")
                .unwrap_or_else(|| toml::Value::Table(toml::Table::new()));
            let mut wrapped = toml::Table::new();
            wrapped.insert(kind, inner);
            over.insert("approximator".to_owned(), toml::Value::Table(wrapped));
        } else {
            over.insert("kind".to_owned(), toml::Value::String(kind));
        }
    }
    merge(&mut entry, over);
    let index = existing.unwrap_or(scenario.controllers.len());
    let spec: ControllerSpec = serde_path_to_error::deserialize(toml::Value::Table(entry))
        .map_err(|e| {
            let path = e.path().to_string();
            let at = if path == "." {
                String::new()
            } else {
                format!(".{path}")
            };
            bad_input(format!(
                "controllers[{index}]{at}: {}",
                e.inner().message().trim()
            ))
        })?;
    let edited = scenario
        .edit(|s| match existing {
            Some(i) => s.controllers[i] = spec,
            None => s.controllers.push(spec),
        })
        .map_err(|e| crate::errors::sim_error(&e))?;
    Ok((edited, name))
}

/// The keyword arguments as a TOML table.
pub(crate) fn keys_table(keys: Option<&Bound<'_, PyDict>>) -> PyResult<toml::Table> {
    keys.map_or_else(|| Ok(toml::Table::new()), |d| table(d, ""))
}
