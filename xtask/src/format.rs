//! How numbers and verdicts are written, the same in the report, on the
//! console and in the tuner's summary.

use crate::check::{self, Failure, Ranking, RmseTable};
use crate::paper;

/// An RMSE value (rad), five decimals.
pub(crate) fn fmt_rmse(v: f64) -> String {
    format!("{v:.5}")
}

/// The values of `v`, each written by `one`, separated by `sep` (per-joint
/// cells and console lines).
pub(crate) fn joined(v: &[f64], sep: &str, one: impl Fn(f64) -> String) -> String {
    v.iter().map(|x| one(*x)).collect::<Vec<_>>().join(sep)
}

/// `ours / theirs`, two decimals.
pub(crate) fn ratio(ours: f64, theirs: f64) -> String {
    format!("{:.2}", ours / theirs)
}

/// The column titles of [`table1_rows`].
pub(crate) const TABLE1_HEADER: [&str; 7] = [
    "Controller",
    "RMSE joint 1 (ours)",
    "joint 1 (paper)",
    "ratio",
    "RMSE joint 2 (ours)",
    "joint 2 (paper)",
    "ratio",
];

/// Table 1 side by side, as rows: scheme, ours j1, paper j1, ratio, ours j2,
/// paper j2, ratio.
pub(crate) fn table1_rows(table: &RmseTable) -> Vec<Vec<String>> {
    paper::SCHEMES
        .iter()
        .chain(paper::REFERENCES.iter())
        .filter_map(|(name, label)| {
            let ours = table.get(*name)?;
            let mut row = vec![(*label).to_owned()];
            for j in 0..2 {
                row.push(fmt_rmse(ours[j]));
                match paper::published(name) {
                    Some(p) => {
                        row.push(format!("{:.4}", p[j]));
                        row.push(ratio(ours[j], p[j]));
                    }
                    None => {
                        row.push("—".to_owned());
                        row.push("—".to_owned());
                    }
                }
            }
            Some(row)
        })
        .collect()
}

/// The scheme order on joint `j`, best first.
pub(crate) fn order_cell(r: &Ranking, j: usize) -> String {
    r.order[j]
        .iter()
        .map(|n| paper::label(n))
        .collect::<Vec<_>>()
        .join(" < ")
}

/// `holds` / `no` per joint, as in the sensitivity table.
pub(crate) fn ranking_cell(r: &Ranking) -> String {
    let v = |b: bool| if b { "holds" } else { "no" };
    format!("j1 {}, j2 {}", v(r.holds[0]), v(r.holds[1]))
}

/// The ranking verdict with the order found, per joint.
pub(crate) fn ranking_sentence(r: &Ranking) -> String {
    let verdict = |b: bool| if b { "holds" } else { "does NOT hold" };
    format!(
        "paper's ranking TFCMAC < RCMAC < CMAC < RBF: joint 1 {} (ours: {}), joint 2 {} (ours: {})",
        verdict(r.holds[0]),
        order_cell(r, 0),
        verdict(r.holds[1]),
        order_cell(r, 1)
    )
}

/// TFCMAC against the paper's bound, per joint.
pub(crate) fn bound_cell(table: &RmseTable) -> String {
    let Some(t) = table.get("tfcmac") else {
        return "no TFCMAC run".to_owned();
    };
    let failing: Vec<usize> = check::paper_bound(table)
        .iter()
        .filter_map(|f| match f {
            Failure::AbovePaper { joint, .. } => Some(*joint),
            _ => None,
        })
        .collect();
    let v = |j: usize| {
        if failing.contains(&j) {
            "above"
        } else {
            "within"
        }
    };
    format!(
        "{} / {}: j1 {}, j2 {}",
        fmt_rmse(t[0]),
        fmt_rmse(t[1]),
        v(1),
        v(2)
    )
}

/// `v` to `digits` significant digits, trailing zeros dropped: plain
/// decimals from 10⁻⁴ to below 10⁶ (`1346.3`, `0.00098175`, `20000`),
/// scientific notation outside (`1.2346e-5`); `0` for zero, `∞`, `−∞` and
/// `NaN` spelled out.
pub(crate) fn significant(v: f64, digits: usize) -> String {
    if v.is_nan() {
        return "NaN".to_owned();
    }
    if v.is_infinite() {
        return if v > 0.0 { "∞" } else { "−∞" }.to_owned();
    }
    if v == 0.0 {
        return "0".to_owned();
    }
    let digits = digits.max(1);
    // The exponent after rounding to `digits` (9.99996 → 1.0000e1).
    let sci = format!("{:.*e}", digits - 1, v);
    let (mantissa, exponent) = sci.split_once('e').unwrap_or((&sci, "0"));
    let exponent: i32 = exponent.parse().unwrap_or(0);
    if (-4..6).contains(&exponent) {
        let decimals = usize::try_from(digits as i32 - 1 - exponent).unwrap_or(0);
        trim_zeros(&format!("{v:.decimals$}")).to_owned()
    } else {
        format!("{}e{exponent}", trim_zeros(mantissa))
    }
}

/// `s` without trailing zeros after a decimal point (and without the point
/// when nothing follows it).
fn trim_zeros(s: &str) -> &str {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        s
    }
}

/// Significant digits of a parameter value in the report's parameter table
/// (the scenario file printed below it has every digit).
pub(crate) const PARAMETER_DIGITS: usize = 6;

/// A parameter value made readable: every JSON value in `s` (an object,
/// array or string, whole or inside the text) becomes a `key = value` list
/// ([`json_text`]), and every number with more than [`PARAMETER_DIGITS`]
/// significant digits is shortened to that many ([`significant`]).
pub(crate) fn readable_value(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    let mut rest = s;
    while let Some(start) = rest.find(['{', '[', '"']) {
        let mut values = serde_json::Deserializer::from_str(&rest[start..]).into_iter::<Json>();
        match values.next() {
            Some(Ok(value)) => {
                let end = start + values.byte_offset();
                out.push_str(&shorten_numbers(&rest[..start]));
                out.push_str(&json_text(&value, start > 0));
                rest = &rest[end..];
            }
            _ => {
                let next = start + rest[start..].chars().next().map_or(1, char::len_utf8);
                out.push_str(&shorten_numbers(&rest[..next]));
                rest = &rest[next..];
            }
        }
    }
    out.push_str(&shorten_numbers(rest));
    out
}

/// A JSON value with its object keys in the order written (the report
/// lists them as the scenario schema orders them).
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Json {
    /// `null`.
    Null,
    /// `true` or `false`.
    Bool(bool),
    /// A number, as Rust writes it (`1.0`, `9`, `-0.5`).
    Number(String),
    /// A string.
    String(String),
    /// An array.
    Array(Vec<Json>),
    /// An object, keys in order.
    Object(Vec<(String, Json)>),
}

impl<'de> serde::Deserialize<'de> for Json {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(JsonVisitor)
    }
}

/// Builds a [`Json`] from any self-describing input.
struct JsonVisitor;

impl<'de> serde::de::Visitor<'de> for JsonVisitor {
    type Value = Json;

    fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("a JSON value")
    }
    fn visit_unit<E>(self) -> Result<Json, E> {
        Ok(Json::Null)
    }
    fn visit_none<E>(self) -> Result<Json, E> {
        Ok(Json::Null)
    }
    fn visit_bool<E>(self, v: bool) -> Result<Json, E> {
        Ok(Json::Bool(v))
    }
    fn visit_i64<E>(self, v: i64) -> Result<Json, E> {
        Ok(Json::Number(v.to_string()))
    }
    fn visit_u64<E>(self, v: u64) -> Result<Json, E> {
        Ok(Json::Number(v.to_string()))
    }
    fn visit_f64<E>(self, v: f64) -> Result<Json, E> {
        Ok(Json::Number(format!("{v:?}")))
    }
    fn visit_str<E>(self, v: &str) -> Result<Json, E> {
        Ok(Json::String(v.to_owned()))
    }
    fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<Json, A::Error> {
        let mut items = Vec::new();
        while let Some(x) = seq.next_element()? {
            items.push(x);
        }
        Ok(Json::Array(items))
    }
    fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<Json, A::Error> {
        let mut entries = Vec::new();
        while let Some(entry) = map.next_entry::<String, Json>()? {
            entries.push(entry);
        }
        Ok(Json::Object(entries))
    }
}

/// A JSON value as text: strings unquoted, `null` as `none`, numbers
/// through [`shorten_numbers`], arrays as `[a, b]`, objects as
/// `key = value, …` in their order. An object tagged by one key
/// (`{"sine": {…}}`) or by a `kind` string (`{"kind": "diagonal", "count":
/// 9}`) reads `sine (…)`, `diagonal (count = 9)`; `nested` puts an untagged
/// object in parentheses too (it sits inside other text).
pub(crate) fn json_text(v: &Json, nested: bool) -> String {
    match v {
        Json::Null => "none".to_owned(),
        Json::Bool(b) => b.to_string(),
        Json::Number(n) => shorten_numbers(n),
        Json::String(s) => s.clone(),
        Json::Array(items) => format!(
            "[{}]",
            items
                .iter()
                .map(|x| json_text(x, true))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        Json::Object(entries) => {
            let pairs = |skip: Option<&str>| {
                entries
                    .iter()
                    .filter(|(k, _)| Some(k.as_str()) != skip)
                    .map(|(k, x)| format!("{k} = {}", json_text(x, true)))
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            let tagged = |tag: &str, inner: String| {
                if inner.is_empty() {
                    tag.to_owned()
                } else {
                    format!("{tag} ({inner})")
                }
            };
            if let Some((_, Json::String(kind))) = entries.iter().find(|(k, _)| k == "kind") {
                return tagged(kind, pairs(Some("kind")));
            }
            if let [(tag, inner @ Json::Object(_))] = entries.as_slice() {
                return tagged(tag, json_text(inner, false));
            }
            if nested {
                format!("({})", pairs(None))
            } else {
                pairs(None)
            }
        }
    }
}

/// `s` with every decimal number of more than [`PARAMETER_DIGITS`]
/// significant digits written to that many (integers stay as they are). A number starts at a digit (or a `-`
/// before one) not preceded by a letter, digit, `_` or `.`, so names such
/// as `l1`, `q₁` or `Eq. 29` are left alone.
pub(crate) fn shorten_numbers(s: &str) -> String {
    let chars: Vec<char> = s.chars().collect();
    let mut out = String::with_capacity(s.len());
    let mut i = 0;
    while i < chars.len() {
        let prev_ok =
            i == 0 || !(chars[i - 1].is_alphanumeric() || matches!(chars[i - 1], '_' | '.'));
        let starts = chars[i].is_ascii_digit()
            || (chars[i] == '-' && chars.get(i + 1).is_some_and(char::is_ascii_digit));
        if !(prev_ok && starts) {
            out.push(chars[i]);
            i += 1;
            continue;
        }
        let mut end = i + 1;
        let digits_from = |mut k: usize| {
            while chars.get(k).is_some_and(char::is_ascii_digit) {
                k += 1;
            }
            k
        };
        end = digits_from(end);
        if chars.get(end) == Some(&'.') && chars.get(end + 1).is_some_and(char::is_ascii_digit) {
            end = digits_from(end + 1);
        }
        if matches!(chars.get(end), Some('e' | 'E')) {
            let sign = usize::from(matches!(chars.get(end + 1), Some('-' | '+')));
            if chars.get(end + 1 + sign).is_some_and(char::is_ascii_digit) {
                end = digits_from(end + 1 + sign);
            }
        }
        let token: String = chars[i..end].iter().collect();
        out.push_str(&shortened(&token));
        i = end;
    }
    out
}

/// `token` (a number literal) to [`PARAMETER_DIGITS`] significant digits
/// when it has more; otherwise, and for integers, unchanged.
fn shortened(token: &str) -> String {
    if !token.contains(['.', 'e', 'E']) {
        return token.to_owned();
    }
    let mantissa = token.split(['e', 'E']).next().unwrap_or(token);
    let count = mantissa
        .chars()
        .filter(char::is_ascii_digit)
        .skip_while(|c| *c == '0')
        .count();
    match token.parse::<f64>() {
        Ok(v) if count > PARAMETER_DIGITS && v.is_finite() => significant(v, PARAMETER_DIGITS),
        _ => token.to_owned(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn significant_digits_without_fixed_exponents() {
        assert_eq!(significant(1346.340764828995, 5), "1346.3");
        assert_eq!(significant(0.0009817479430199853, 5), "0.00098175");
        assert_eq!(significant(4.0, 5), "4");
        assert_eq!(significant(20000.0, 5), "20000");
        assert_eq!(significant(-0.5, 3), "-0.5");
        assert_eq!(
            significant(9.99996, 5),
            "10",
            "rounding carries into the exponent"
        );
        assert_eq!(significant(99999.7, 5), "100000");
        assert_eq!(significant(999999.7, 5), "1e6");
        assert_eq!(significant(1.23456e-5, 3), "1.23e-5");
        assert_eq!(significant(3.9790022517862833, 6), "3.979");
        assert_eq!(significant(0.0, 5), "0");
        assert_eq!(significant(f64::INFINITY, 5), "∞");
        assert_eq!(significant(f64::NAN, 5), "NaN");
        assert_ne!(significant(1346.34, 5), "1.3463e3");
    }

    #[test]
    fn long_decimals_are_shortened_and_integers_and_names_kept() {
        assert_eq!(
            shorten_numbers("η₁ = 11658.830694272143, η₂ = 0, n_j = 4 layers, l1 = 1.0"),
            "η₁ = 11658.8, η₂ = 0, n_j = 4 layers, l1 = 1.0"
        );
        assert_eq!(
            shorten_numbers("q = [0.09, -0.09], -3.9790022517862833"),
            "q = [0.09, -0.09], -3.979"
        );
        assert_eq!(
            shorten_numbers("seed 12345678901234567"),
            "seed 12345678901234567"
        );
        assert_eq!(shorten_numbers("x1.23456789 Eq. 29"), "x1.23456789 Eq. 29");
        assert_eq!(shorten_numbers("1.2345678e-7 s"), "1.23457e-7 s");
    }

    #[test]
    fn json_becomes_key_value_lists_in_the_written_order() {
        assert_eq!(
            readable_value(r#"{"two_link":{"l1":1.0,"m1":0.8,"g":9.8}}"#),
            "two_link (l1 = 1.0, m1 = 0.8, g = 9.8)"
        );
        assert_eq!(
            readable_value(
                r#"{"robust":"sign","width_floor":null,"param_bound":null,"torque_limit":12.345678901}"#
            ),
            "robust = sign, width_floor = none, param_bound = none, torque_limit = 12.3457"
        );
        assert_eq!(readable_value(r#""state""#), "state");
        assert_eq!(
            readable_value(
                r#"centres {"kind":"diagonal","count":9}, adaptive false, init {"kind":"zeros"}"#
            ),
            "centres diagonal (count = 9), adaptive false, init zeros"
        );
        assert_eq!(
            readable_value(r#"init {"scale":0.5,"seed":7}"#),
            "init (scale = 0.5, seed = 7)"
        );
        assert_eq!(
            readable_value("[[-0.22, 0.22], [-0.62, 0.62]]"),
            "[[-0.22, 0.22], [-0.62, 0.62]]"
        );
        assert_eq!(readable_value("diag [1.5, 2.0]"), "diag [1.5, 2.0]");
        // Not JSON: left as it is.
        assert_eq!(
            readable_value("[q₁d, q̇₁d] and {a, b} \"open"),
            "[q₁d, q̇₁d] and {a, b} \"open"
        );
        let raw = r#"{"robust":"sign","leakage":"none"}"#;
        let read = readable_value(raw);
        assert!(!read.contains(['{', '"', ':']), "{read}");
    }
}
