//! The CSV form of a [`Trace`].
//!
//! # CSV format
//!
//! One header line, then one line per controller sample, comma-separated,
//! numbers in Rust's shortest round-trip decimal form (so a trace read back
//! is bit-identical). Joints are numbered from 1. Columns, in this order
//! (shown for `dof = 2`):
//!
//! ```text
//! t, q1, q2, dq1, dq2, q_des1, q_des2, dq_des1, dq_des2, e1, e2,
//! alpha1, alpha2, tau1, tau2, [f_hat1, f_hat2,] [f_star1, f_star2,] l1, [param_norm]
//! ```
//!
//! `dq` is the joint velocity `q̇`, `q_des`/`dq_des` the desired position and
//! velocity (the paper's `q_d`, `q̇_d`); bracketed groups are present only
//! when recorded. Traces with the former velocity columns `qd1…` and
//! `qd_des1…` are read as well.

use std::io::{BufRead, BufReader};
use std::path::Path;

use crate::SimError;
use crate::atomic::write_atomic;
use crate::engine::Trace;

impl Trace {
    /// Writes the trace as CSV (format in the module docs), atomically.
    #[track_caller]
    pub fn write_csv(&self, path: &Path) -> Result<(), SimError> {
        self.assert_consistent();
        let groups = self.groups();
        let header = self.csv_header();
        write_atomic(path, |w| {
            writeln!(w, "{header}")?;
            for k in 0..self.len() {
                write!(w, "{}", self.t[k])?;
                for (_, per_joint, data) in &groups {
                    if *per_joint {
                        for v in &data[k * self.dof..(k + 1) * self.dof] {
                            write!(w, ",{v}")?;
                        }
                    } else {
                        write!(w, ",{}", data[k])?;
                    }
                }
                writeln!(w)?;
            }
            Ok(())
        })
    }

    /// Reads a trace written by [`Trace::write_csv`]. The header must have
    /// exactly the documented columns; any malformed line is a
    /// [`SimError::TraceFormat`] naming the line. A file that is missing or
    /// cannot be read (a directory, not UTF-8) is [`SimError::Input`]: bad
    /// input, exit code 2, like a malformed file.
    ///
    /// ```
    /// let e = sim::Trace::read_csv(std::path::Path::new("/no/such/trace.csv")).unwrap_err();
    /// assert!(matches!(e, sim::SimError::Input { .. }));
    /// assert_eq!(e.kind(), sim::ErrorKind::BadInput);
    /// ```
    pub fn read_csv(path: &Path) -> Result<Self, SimError> {
        let input = |source| SimError::Input {
            path: path.to_path_buf(),
            source,
        };
        let file = std::fs::File::open(path).map_err(input)?;
        let bad = |line: usize, reason: String| SimError::TraceFormat {
            path: path.to_path_buf(),
            line,
            reason,
        };
        let mut lines = BufReader::new(file).lines();
        let header = match lines.next() {
            Some(h) => h.map_err(input)?,
            None => return Err(bad(1, "empty file (no header)".to_owned())),
        };
        let header = renamed_columns(header.trim_end());
        let cols: Vec<&str> = header.split(',').collect();
        if cols.first() != Some(&"t") {
            return Err(bad(1, "first column must be `t`".to_owned()));
        }
        let dof = cols
            .iter()
            .filter(|c| {
                c.strip_prefix('q')
                    .is_some_and(|d| !d.is_empty() && d.bytes().all(|b| b.is_ascii_digit()))
            })
            .count();
        if dof == 0 {
            return Err(bad(1, "no joint columns `q1`, `q2`, …".to_owned()));
        }
        let mut trace = Trace {
            dof,
            ..Trace::default()
        };
        // Mark optional groups present so that `groups()` yields the layout
        // the header claims, then compare headers.
        let has = |name: &str| cols.contains(&name);
        if has("f_hat1") {
            trace.f_hat.push(0.0);
        }
        if has("f_star1") {
            trace.f_star.push(0.0);
        }
        if has("param_norm") {
            trace.param_norm.push(0.0);
        }
        let expected = trace.csv_header();
        if header != expected {
            return Err(bad(
                1,
                format!("header does not match the trace format; expected `{expected}`"),
            ));
        }
        let layout: Vec<(&'static str, bool)> =
            trace.groups().iter().map(|(n, p, _)| (*n, *p)).collect();
        trace.f_hat.clear();
        trace.f_star.clear();
        trace.param_norm.clear();
        let width = cols.len();
        for (i, line) in lines.enumerate() {
            let lineno = i + 2;
            let line = line.map_err(input)?;
            if line.trim().is_empty() {
                continue;
            }
            let fields: Vec<&str> = line.trim_end().split(',').collect();
            if fields.len() != width {
                return Err(bad(
                    lineno,
                    format!("{} fields, expected {width}", fields.len()),
                ));
            }
            let mut vals = fields.iter().enumerate().map(|(c, s)| {
                s.parse::<f64>().map_err(|_| {
                    bad(
                        lineno,
                        format!("column `{}`: `{s}` is not a number", cols[c]),
                    )
                })
            });
            trace.t.push(vals.next().expect("width ≥ 1")?);
            for (name, per_joint) in &layout {
                let count = if *per_joint { dof } else { 1 };
                for _ in 0..count {
                    let v = vals.next().expect("width checked")?;
                    trace.signal_mut(name).push(v);
                }
            }
        }
        Ok(trace)
    }
}

/// `header` with the former velocity column names (`qd1`, `qd_des1`, …)
/// replaced by the current ones (`dq1`, `dq_des1`, …).
fn renamed_columns(header: &str) -> String {
    let joint = |rest: &str| !rest.is_empty() && rest.bytes().all(|b| b.is_ascii_digit());
    header
        .split(',')
        .map(|c| match (c.strip_prefix("qd_des"), c.strip_prefix("qd")) {
            (Some(j), _) if joint(j) => format!("dq_des{j}"),
            (_, Some(j)) if joint(j) => format!("dq{j}"),
            _ => c.to_owned(),
        })
        .collect::<Vec<_>>()
        .join(",")
}

#[cfg(test)]
#[allow(
    clippy::float_cmp,
    reason = "tests check exact (bit-identical) values on purpose"
)]
mod tests {
    use super::*;

    fn sample_trace(with_optional: bool) -> Trace {
        let mut tr = Trace::with_capacity(2, 3);
        for k in 0..3 {
            let x = k as f64;
            tr.t.push(x * 1e-3);
            for j in 0..2 {
                let y = x + j as f64;
                tr.q.push(0.1 * y + 1e-17);
                tr.dq.push(-y / 3.0);
                tr.q_des.push(y.sin());
                tr.dq_des.push(y.cos());
                tr.e.push(std::f64::consts::PI * y);
                tr.alpha.push(1e-300 * y);
                tr.tau.push(-1e10 * y);
                if with_optional {
                    tr.f_hat.push(y * 7.0);
                    tr.f_star.push(y / 7.0);
                }
            }
            tr.l1.push(x.sqrt());
            if with_optional {
                tr.param_norm.push(2.0 * x);
            }
        }
        tr
    }

    fn tmp(name: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("sim-trace-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir.join(name)
    }

    #[test]
    fn csv_round_trip_is_bit_identical() {
        for opt in [false, true] {
            let tr = sample_trace(opt);
            let p = tmp(&format!("rt{opt}.csv"));
            tr.write_csv(&p).unwrap();
            let back = Trace::read_csv(&p).unwrap();
            assert_eq!(back, tr);
        }
    }

    #[test]
    fn header_is_documented_layout() {
        let tr = sample_trace(true);
        assert_eq!(
            tr.csv_header(),
            "t,q1,q2,dq1,dq2,q_des1,q_des2,dq_des1,dq_des2,e1,e2,alpha1,alpha2,tau1,tau2,\
             f_hat1,f_hat2,f_star1,f_star2,l1,param_norm"
        );
        assert_eq!(
            sample_trace(false).csv_header(),
            "t,q1,q2,dq1,dq2,q_des1,q_des2,dq_des1,dq_des2,e1,e2,alpha1,alpha2,tau1,tau2,l1"
        );
    }

    #[test]
    fn traces_with_the_former_velocity_column_names_are_read() {
        let tr = sample_trace(true);
        let p = tmp("new-names.csv");
        tr.write_csv(&p).unwrap();
        let text = std::fs::read_to_string(&p).unwrap();
        let (header, body) = text.split_once('\n').unwrap();
        let old_header = header.replace("dq_des", "qd_des").replace(",dq", ",qd");
        assert!(old_header.contains(",qd1,qd2,") && old_header.contains(",qd_des1,"));
        let old = tmp("old-names.csv");
        std::fs::write(&old, format!("{old_header}\n{body}")).unwrap();
        assert_eq!(Trace::read_csv(&old).unwrap(), tr);
        // A column that is neither name is still refused.
        let wrong = tmp("wrong-names.csv");
        std::fs::write(
            &wrong,
            format!("{}\n{body}", header.replace(",dq1,", ",vel1,")),
        )
        .unwrap();
        assert!(matches!(
            Trace::read_csv(&wrong),
            Err(SimError::TraceFormat { line: 1, .. })
        ));
    }

    /// Replaces field `field` of line index `line` (0 = header) by `zz`.
    fn corrupt_field(text: &str, line: usize, field: usize) -> String {
        text.lines()
            .enumerate()
            .map(|(i, l)| {
                if i == line {
                    let mut f: Vec<&str> = l.split(',').collect();
                    f[field] = "zz";
                    f.join(",") + "\n"
                } else {
                    format!("{l}\n")
                }
            })
            .collect()
    }

    #[test]
    fn malformed_files_name_the_line() {
        let tr = sample_trace(false);
        let p = tmp("bad.csv");
        tr.write_csv(&p).unwrap();
        let text = std::fs::read_to_string(&p).unwrap();
        let cases = [
            (corrupt_field(&text, 2, 3), 3),
            (text.replace("alpha1", "alphaX"), 1),
            (format!("{text}1,2,3\n"), 5),
            (String::new(), 1),
        ];
        for (body, line) in cases {
            std::fs::write(&p, body).unwrap();
            match Trace::read_csv(&p) {
                Err(SimError::TraceFormat { line: l, .. }) => assert_eq!(l, line),
                other => panic!("expected TraceFormat at line {line}, got {other:?}"),
            }
        }
        assert!(matches!(
            Trace::read_csv(&tmp("absent.csv")),
            Err(SimError::Input { .. })
        ));
    }
}
