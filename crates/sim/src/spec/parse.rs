//! Locating a TOML error: the dotted key path and line of the entry it is
//! about.

use crate::SimError;

/// Turns a TOML error into [`SimError::ScenarioParse`] with the key path at
/// the error's position, refined to the offending key inside the table when
/// the parser could only point at the table (see [`refine`]).
pub(super) fn parse_error(text: &str, e: &toml::de::Error) -> SimError {
    let message = e.message().trim().to_owned();
    let (line, column, key) = match e.span() {
        Some(span) => {
            let entries = entries(text).unwrap_or_default();
            match key_path_at(&entries, span.start) {
                Some(key) => {
                    let (key, at) = refine(&entries, &key, &message)
                        .map_or((key, span.start), |(k, at)| (k, at));
                    let (l, c) = line_column(text, at);
                    (l, c, Some(key))
                }
                None => {
                    let (l, c) = line_column(text, span.start);
                    (l, c, None)
                }
            }
        }
        None => (0, 0, None),
    };
    SimError::ScenarioParse {
        file: None,
        key,
        line,
        column,
        message,
        urdf: super::take_urdf_error(),
    }
}

pub(super) fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before
        .rfind('\n')
        .map_or(before.len(), |p| before.len() - p - 1)
        + 1;
    (line, column)
}

/// What a key or value of the document is, as far as error messages need.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum Leaf {
    /// A key (its span is the key's text).
    Key,
    Str(String),
    Int(Option<i128>),
    Float(Option<f64>),
    Bool(bool),
    Array,
    Table,
    Other,
}

/// One key or value of the document: its span, dotted path and kind.
#[derive(Debug, Clone)]
pub(super) struct Entry {
    span: std::ops::Range<usize>,
    path: String,
    leaf: Leaf,
}

/// Every key and value of the document, in document order (`None` when
/// the text is not TOML at all).
pub(super) fn entries(text: &str) -> Option<Vec<Entry>> {
    let doc = toml::de::DeTable::parse(text).ok()?;
    let mut out = Vec::new();
    collect_table(doc.get_ref(), "", &mut out);
    Some(out)
}

/// The dotted key path of the innermost key or value whose source span
/// contains `offset` (or, failing that, the last one that starts before it).
pub(super) fn key_path_at(entries: &[Entry], offset: usize) -> Option<String> {
    let containing = entries
        .iter()
        .filter(|e| e.span.start <= offset && offset < e.span.end.max(e.span.start + 1))
        .min_by_key(|e| e.span.end - e.span.start);
    let chosen = containing.or_else(|| {
        entries
            .iter()
            .filter(|e| e.span.start <= offset)
            .max_by_key(|e| (e.span.start, std::cmp::Reverse(e.span.end)))
    })?;
    Some(chosen.path.clone())
}

/// Where the key `path` is written (its key's offset; for an array item,
/// the item's), if the document has it.
pub(super) fn key_path_at_exact(entries: &[Entry], path: &str) -> Option<usize> {
    let mut at = entries.iter().filter(|e| e.path == path);
    let first = at.next()?;
    Some(
        std::iter::once(first)
            .chain(at)
            .find(|e| e.leaf == Leaf::Key)
            .unwrap_or(first)
            .span
            .start,
    )
}

/// The first `` `quoted` `` word of a message.
pub(super) fn first_quoted(message: &str) -> Option<&str> {
    let rest = &message[message.find('`')? + 1..];
    Some(&rest[..rest.find('`')?])
}

/// Does `leaf` render as serde's `Unexpected` text `what` (`string "x"`,
/// ``integer `-1` ``, ``floating point `1.5` ``, ``boolean `true` ``,
/// `sequence`, `map`)?
pub(super) fn renders_as(leaf: &Leaf, what: &str) -> bool {
    let quoted = || first_quoted(what).unwrap_or_default();
    match leaf {
        Leaf::Str(s) => what == format!("string {s:?}"),
        Leaf::Int(i) => {
            what.starts_with("integer ") && i.is_some() && quoted().parse::<i128>().ok() == *i
        }
        Leaf::Float(f) => {
            what.starts_with("floating point ")
                && match (f, quoted().parse::<f64>()) {
                    (Some(a), Ok(b)) => a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()),
                    _ => false,
                }
        }
        Leaf::Bool(b) => what == format!("boolean `{b}`"),
        Leaf::Array => what == "sequence",
        Leaf::Table => what == "map",
        Leaf::Key | Leaf::Other => false,
    }
}

/// Refines an error reported at the table `key` to the key inside it that
/// the message is about, with that key's position. Tables the TOML
/// deserialiser only sees as a whole (internally tagged enums such as
/// `[integrator]`, upstream types validated while they are deserialised such
/// as `plant.friction`) report their errors at the table; the message then
/// names the key (`unknown field`, `missing field`, a parameter name in
/// backquotes) or shows the offending value (`invalid type: string "x"`),
/// which identifies it when exactly one key under the table fits.
pub(super) fn refine(entries: &[Entry], key: &str, message: &str) -> Option<(String, usize)> {
    let under = |e: &&Entry| {
        e.path.len() > key.len()
            && e.path.starts_with(key)
            && matches!(e.path.as_bytes()[key.len()], b'.' | b'[')
    };
    let unique = |matches: &mut dyn Iterator<Item = &Entry>| -> Option<(String, usize)> {
        let mut found: Option<&Entry> = None;
        for e in matches {
            match found {
                Some(f) if f.path != e.path => return None,
                Some(_) => {}
                None => found = Some(e),
            }
        }
        found.map(|e| (e.path.clone(), e.span.start))
    };
    if let Some(rest) = message.strip_prefix("unknown field ") {
        let name = first_quoted(rest)?;
        let last = |p: &str| p.rsplit('.').next().map(str::to_owned);
        return unique(
            &mut entries
                .iter()
                .filter(under)
                .filter(|e| last(&e.path).as_deref() == Some(name)),
        );
    }
    if let Some(rest) = message.strip_prefix("missing field ") {
        let name = first_quoted(rest)?;
        let table = entries
            .iter()
            .find(|e| e.path == key && e.leaf == Leaf::Table)?;
        return Some((format!("{key}.{name}"), table.span.start));
    }
    for prefix in ["invalid type: ", "invalid value: "] {
        if let Some(rest) = message.strip_prefix(prefix) {
            let what = rest.split(", expected").next().unwrap_or(rest);
            return unique(
                &mut entries
                    .iter()
                    .filter(under)
                    .filter(|e| renders_as(&e.leaf, what)),
            );
        }
    }
    // A validating deserialiser names the parameter: `c[1]`, `links[0].mass`.
    let name = first_quoted(message)?;
    let tail = format!(".{name}");
    unique(
        &mut entries
            .iter()
            .filter(under)
            .filter(|e| e.path.ends_with(&tail)),
    )
}

pub(super) fn collect_table(table: &toml::de::DeTable<'_>, prefix: &str, out: &mut Vec<Entry>) {
    for (k, v) in table.iter() {
        let path = if prefix.is_empty() {
            k.get_ref().to_string()
        } else {
            format!("{prefix}.{}", k.get_ref())
        };
        out.push(Entry {
            span: k.span(),
            path: path.clone(),
            leaf: Leaf::Key,
        });
        collect_value(v, &path, out);
    }
}

pub(super) fn collect_value(
    v: &toml::Spanned<toml::de::DeValue<'_>>,
    path: &str,
    out: &mut Vec<Entry>,
) {
    use toml::de::DeValue;
    let leaf = match v.get_ref() {
        DeValue::String(s) => Leaf::Str(s.to_string()),
        DeValue::Integer(i) => Leaf::Int(i128::from_str_radix(i.as_str(), i.radix()).ok()),
        DeValue::Float(f) => Leaf::Float(f.as_str().parse().ok()),
        DeValue::Boolean(b) => Leaf::Bool(*b),
        DeValue::Array(_) => Leaf::Array,
        DeValue::Table(_) => Leaf::Table,
        _ => Leaf::Other,
    };
    out.push(Entry {
        span: v.span(),
        path: path.to_owned(),
        leaf,
    });
    match v.get_ref() {
        DeValue::Table(t) => collect_table(t, path, out),
        DeValue::Array(a) => {
            for (i, item) in a.iter().enumerate() {
                collect_value(item, &format!("{path}[{i}]"), out);
            }
        }
        _ => {}
    }
}
