//! The run phase of `reproduce-paper`: every closed-loop run of the report
//! in one parallel batch, sorted into the main runs, the sensitivity study,
//! the affine-consequent diagnostic and the errata diagnostic.

use rayon::prelude::*;

use crate::check::{ErrataTables, RmseTable};
use crate::errata;
use crate::error::Error;
use crate::paper;
use crate::setup::{Outcome, Setup};

/// All controllers of the report: the four schemes, then the references.
fn all_controllers() -> Vec<&'static str> {
    paper::SCHEMES
        .iter()
        .chain(paper::REFERENCES.iter())
        .map(|(n, _)| *n)
        .collect()
}

/// The four schemes of Table 1.
fn schemes() -> Vec<&'static str> {
    paper::SCHEMES.iter().map(|(n, _)| *n).collect()
}

/// One closed-loop run of the report's parallel batch.
#[derive(Debug, Clone, Copy)]
enum Job {
    /// A controller of Table 1 on the shipped scenario.
    Main(&'static str),
    /// A scheme under sensitivity variation `.0`.
    Variation(usize, &'static str),
    /// The affine-consequent TFCMAC diagnostic.
    Affine,
    /// A controller on the plant of `errata::VARIANTS[.0]`.
    Errata(usize, &'static str),
    /// A scheme of the robust-tuned scenario on the paper run.
    Robust(&'static str),
    /// A scheme with a complete network per joint, under the nominal
    /// (`false`) or the robust tuning (`true`).
    PerJoint(bool, &'static str),
    /// The first `arms::PREFIX` s of a controller on tuned arm `.0`.
    ArmPrefix(usize, &'static str),
}

/// The runs of one printed-Eq. (29) variant (the errata diagnostic).
#[derive(Debug, Clone)]
pub(crate) struct ErrataRun {
    /// Which terms are printed.
    pub(crate) label: &'static str,
    /// RMSE of the controllers whose run succeeded.
    pub(crate) table: RmseTable,
    /// `label: reason` of the runs that failed.
    pub(crate) failures: Vec<String>,
}

/// The durations of the sensitivity study (s).
const DURATIONS: [f64; 3] = [10.0, 20.0, 40.0];

/// One variation of the sensitivity study.
struct Variation {
    /// `Some((v, t))`: derived from variation `v`'s runs by keeping `t ≤ t`.
    prefix: Option<(usize, f64)>,
    /// What is varied (`duration`, `sample time`, `learning rates`).
    axis: &'static str,
    /// The value, as shown.
    value: String,
    /// The scenario.
    setup: Setup,
}

/// One row of the sensitivity study: the four schemes under one variation.
#[derive(Debug, Clone)]
pub(crate) struct Sensitivity {
    /// What is varied (`duration`, `sample time`, `learning rates`).
    pub(crate) axis: &'static str,
    /// The value, as shown.
    pub(crate) value: String,
    /// RMSE of the schemes whose run succeeded.
    pub(crate) table: RmseTable,
    /// `name: reason` of the runs that failed.
    pub(crate) failures: Vec<String>,
}

/// Everything the report needs from the runs.
#[derive(Debug, Clone)]
pub(crate) struct Runs {
    /// The main runs, one per controller, schemes first.
    pub(crate) outcomes: Vec<Outcome>,
    /// The sensitivity study, one row per variation.
    pub(crate) sensitivity: Vec<Sensitivity>,
    /// `label |Δ| = …`: the prefix of each long run against the main run.
    pub(crate) prefix_check: Vec<String>,
    /// RMSE of TFCMAC with an affine consequent (`None`: the run failed).
    pub(crate) affine: Option<[f64; 2]>,
    /// The robust-tuned schemes on the paper run (`paper-robust.toml`;
    /// empty when the file is absent).
    pub(crate) robust: Vec<Outcome>,
    /// The errata diagnostic, one entry per variant (none for a plant that
    /// is not the two-link arm).
    pub(crate) errata: Vec<ErrataRun>,
    /// The multi-output diagnostic: each scheme with a complete network per
    /// joint, the nominal tuning then the robust one (`Err`: why the run
    /// failed).
    pub(crate) per_joint: Vec<PerJointRun>,
    /// The arms' regression runs: arm, controller, RMSE per joint over the
    /// first `arms::PREFIX` s (or why the run failed).
    pub(crate) arm_prefix: Vec<ArmPrefixRun>,
}

/// One regression run of the arms' record.
#[derive(Debug, Clone)]
pub(crate) struct ArmPrefixRun {
    /// The arm's scenario stem.
    pub(crate) arm: String,
    /// The controller.
    pub(crate) controller: &'static str,
    /// RMSE of `q_j` over the prefix, or why the run failed.
    pub(crate) rmse_q: Result<Vec<f64>, String>,
}

/// One run of the multi-output diagnostic.
#[derive(Debug, Clone)]
pub(crate) struct PerJointRun {
    /// The scheme.
    pub(crate) controller: &'static str,
    /// Under the robust tuning (`paper-robust.toml`) or the nominal one.
    pub(crate) robust: bool,
    /// The run, or why it failed.
    pub(crate) outcome: Result<Outcome, String>,
}

impl Runs {
    /// The RMSE of the main runs (Table 1 and the references).
    pub(crate) fn table(&self) -> RmseTable {
        self.outcomes
            .iter()
            .map(|o| (o.controller.clone(), o.rmse_q))
            .collect()
    }

    /// The RMSE of the multi-output diagnostic's runs that succeeded, keyed
    /// `nominal tuning, per joint` and `robust tuning, per joint`.
    pub(crate) fn per_joint_tables(&self) -> ErrataTables {
        let mut tables = ErrataTables::new();
        for p in &self.per_joint {
            if let Ok(o) = &p.outcome {
                let key = if p.robust {
                    "robust tuning, per joint"
                } else {
                    "nominal tuning, per joint"
                };
                tables
                    .entry(key.to_owned())
                    .or_default()
                    .insert(o.controller.clone(), o.rmse_q);
            }
        }
        tables
    }

    /// The RMSE of the robust-tuned schemes on the paper run.
    pub(crate) fn robust_table(&self) -> RmseTable {
        self.robust
            .iter()
            .map(|o| (o.controller.clone(), o.rmse_q))
            .collect()
    }
}

/// The variations of the sensitivity study and the index of the longest
/// duration. The 10 s and 20 s rows are prefixes of the 40 s runs: the loop
/// is causal and fixed-step, so the first 10 s of a 40 s run are the 10 s
/// run (checked in the report against the main runs).
fn variations(setup: &Setup) -> Result<(Vec<Variation>, usize), Error> {
    let mut variations = Vec::new();
    let longest = *DURATIONS.last().expect("durations");
    let long_index = DURATIONS.len() - 1;
    for d in DURATIONS {
        variations.push(Variation {
            axis: "duration",
            value: format!("{d} s"),
            setup: setup.with_duration(longest)?,
            prefix: (d < longest).then_some((long_index, d)),
        });
    }
    let ts = setup.sample_time();
    for f in [0.5, 2.0] {
        variations.push(Variation {
            axis: "sample time",
            value: format!("{} ms", ts * f * 1e3),
            setup: setup.with_sample_time(ts * f)?,
            prefix: None,
        });
    }
    for f in [0.5, 2.0] {
        variations.push(Variation {
            axis: "learning rates",
            value: format!("× {f}"),
            setup: setup.with_rates_scaled(f)?,
            prefix: None,
        });
    }
    Ok((variations, long_index))
}

/// The batch of runs, run: the jobs and their results in job order.
pub(crate) struct Batch {
    variations: Vec<Variation>,
    long_index: usize,
    errata_variants: usize,
    jobs: Vec<Job>,
    results: Vec<Result<Outcome, Error>>,
    arms: Vec<(String, Setup)>,
}

impl Batch {
    /// Runs every job of the report on all cores: the main runs, the
    /// sensitivity variations, the affine diagnostic and every controller on
    /// each printed-Eq. (29) plant (skipped for a plant that is not the
    /// two-link arm, which the stated-settings guard reports anyway).
    pub(crate) fn run(
        setup: &Setup,
        robust: Option<Setup>,
        arms: &[(String, Setup)],
    ) -> Result<Self, Error> {
        let names = all_controllers();
        let available = setup.controllers();
        if let Some(missing) = names.iter().find(|n| !available.iter().any(|a| a == *n)) {
            return Err(Error::Sim(sim::SimError::UnknownController {
                name: (*missing).to_owned(),
                available,
            }));
        }
        let (variations, long_index) = variations(setup)?;
        let mut jobs: Vec<Job> = names.iter().map(|&n| Job::Main(n)).collect();
        for (i, v) in variations.iter().enumerate() {
            if v.prefix.is_none() {
                jobs.extend(schemes().into_iter().map(|n| Job::Variation(i, n)));
            }
        }
        let affine_setup = setup.with_affine_tfcmac()?;
        jobs.push(Job::Affine);
        let per_joint = [
            Some(setup.with_multi_output(sim::spec::MultiOutput::PerJoint)?),
            robust
                .as_ref()
                .map(|r| r.with_multi_output(sim::spec::MultiOutput::PerJoint))
                .transpose()?,
        ];
        for (k, s) in per_joint.iter().enumerate() {
            if s.is_some() {
                jobs.extend(schemes().into_iter().map(|n| Job::PerJoint(k == 1, n)));
            }
        }
        let arm = setup.two_link_arm();
        let errata_variants = if arm.is_some() {
            errata::VARIANTS.len()
        } else {
            0
        };
        for k in 0..errata_variants {
            jobs.extend(names.iter().map(|&n| Job::Errata(k, n)));
        }
        if robust.is_some() {
            jobs.extend(schemes().into_iter().map(Job::Robust));
        }
        for k in 0..arms.len() {
            jobs.extend(
                crate::arms::CONTROLLERS
                    .iter()
                    .map(|&n| Job::ArmPrefix(k, n)),
            );
        }
        let results = jobs
            .par_iter()
            .map(|job| match *job {
                Job::Main(name) => setup.run(name),
                Job::Variation(v, name) => variations[v].setup.run(name),
                Job::Affine => affine_setup.run("tfcmac"),
                Job::Errata(k, name) => {
                    let arm = arm.expect("errata jobs only for the two-link arm");
                    let body = errata::PrintedArm {
                        arm,
                        printed: errata::VARIANTS[k].0,
                    };
                    setup.run_on_body(name, body)
                }
                Job::Robust(name) => robust
                    .as_ref()
                    .expect("robust jobs only with the robust scenario")
                    .run(name),
                Job::PerJoint(r, name) => per_joint[usize::from(r)]
                    .as_ref()
                    .expect("per-joint jobs only for a loaded tuning")
                    .run(name),
                Job::ArmPrefix(k, name) => arms[k].1.run(name),
            })
            .collect();
        Ok(Self {
            variations,
            long_index,
            errata_variants,
            jobs,
            results,
            arms: arms.to_vec(),
        })
    }

    /// Sorts the results into [`Runs`]: derives the prefix rows of the
    /// sensitivity study and checks the prefixes against the main runs.
    /// Fails when a main run failed.
    pub(crate) fn collect(self, setup: &Setup) -> Result<Runs, Error> {
        let Batch {
            variations,
            long_index,
            errata_variants,
            jobs,
            results,
            arms,
        } = self;
        let mut outcomes = Vec::new();
        let mut per_variation: Vec<Vec<Result<Outcome, String>>> =
            vec![Vec::new(); variations.len()];
        let mut affine = None;
        let mut robust = Vec::new();
        let mut per_joint = Vec::new();
        let mut arm_prefix = Vec::new();
        let mut errata_runs: Vec<ErrataRun> = errata::VARIANTS
            .iter()
            .take(errata_variants)
            .map(|(_, label)| ErrataRun {
                label,
                table: RmseTable::new(),
                failures: Vec::new(),
            })
            .collect();
        for (job, r) in jobs.iter().zip(&results) {
            match *job {
                Job::Main(name) => match r {
                    Ok(o) => outcomes.push(o.clone()),
                    Err(e) => {
                        return Err(Error::RunFailed {
                            controller: name.to_owned(),
                            reason: e.to_string(),
                        });
                    }
                },
                Job::Variation(v, _) => per_variation[v].push(match r {
                    Ok(o) => Ok(o.clone()),
                    Err(e) => Err(e.to_string()),
                }),
                Job::Affine => affine = r.as_ref().ok().map(|o| o.rmse_q),
                Job::Errata(k, name) => match r {
                    Ok(o) => {
                        errata_runs[k].table.insert(name.to_owned(), o.rmse_q);
                    }
                    Err(e) => errata_runs[k]
                        .failures
                        .push(format!("{}: {e}", paper::label(name))),
                },
                Job::ArmPrefix(k, controller) => arm_prefix.push(ArmPrefixRun {
                    arm: arms[k].0.clone(),
                    controller,
                    rmse_q: match r {
                        Ok(o) => Ok(arms[k].1.rmse_per_joint(o)),
                        Err(e) => Err(e.to_string()),
                    },
                }),
                Job::PerJoint(robust, controller) => per_joint.push(PerJointRun {
                    controller,
                    robust,
                    outcome: r.as_ref().map_err(ToString::to_string).cloned(),
                }),
                Job::Robust(name) => match r {
                    Ok(o) => robust.push(o.clone()),
                    Err(e) => {
                        return Err(Error::RunFailed {
                            controller: format!("{name} (paper-robust.toml)"),
                            reason: e.to_string(),
                        });
                    }
                },
            }
        }
        drop(results);
        for (i, v) in variations.iter().enumerate() {
            if let Some((source, t_end)) = v.prefix {
                per_variation[i] = per_variation[source]
                    .iter()
                    .map(|r| {
                        r.as_ref()
                            .map(|o| setup.prefix(o, t_end))
                            .map_err(Clone::clone)
                    })
                    .collect();
            }
        }
        let prefix_check = prefix_check(setup, &per_variation[long_index], &outcomes);
        let schemes = schemes();
        let sensitivity = variations
            .into_iter()
            .zip(&per_variation)
            .map(|(v, runs)| Sensitivity {
                axis: v.axis,
                value: v.value,
                failures: runs
                    .iter()
                    .zip(&schemes)
                    .filter_map(|(r, n)| r.as_ref().err().map(|e| format!("{n}: {e}")))
                    .collect(),
                table: runs
                    .iter()
                    .filter_map(|r| r.as_ref().ok())
                    .map(|o| (o.controller.clone(), o.rmse_q))
                    .collect(),
            })
            .collect();
        Ok(Runs {
            outcomes,
            sensitivity,
            prefix_check,
            affine,
            robust,
            errata: errata_runs,
            per_joint,
            arm_prefix,
        })
    }
}

/// The prefix of the long runs at the shipped duration must reproduce the
/// main runs: `label |Δ| = …` per scheme.
fn prefix_check(
    setup: &Setup,
    long_runs: &[Result<Outcome, String>],
    outcomes: &[Outcome],
) -> Vec<String> {
    long_runs
        .iter()
        .filter_map(|r| r.as_ref().ok())
        .filter_map(|long| {
            let main = outcomes.iter().find(|o| o.controller == long.controller)?;
            let p = setup.prefix(long, setup.duration());
            let d = (0..2)
                .map(|j| (p.rmse_q[j] - main.rmse_q[j]).abs())
                .fold(0.0, f64::max);
            Some(format!("{} |Δ| = {d:.1e}", paper::label(&long.controller)))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use rayon::prelude::*;

    #[test]
    fn results_keep_the_job_order() {
        // The batch relies on rayon's indexed `collect` keeping job order.
        let map = |jobs: &[u64]| -> Vec<u64> {
            jobs.par_iter()
                .map(|&j| {
                    // Uneven work so that threads finish out of order.
                    (0..(50 - j) * 1000).fold(j, |a, b| a.wrapping_add(b % 3))
                        - (0..(50 - j) * 1000).fold(0, |a, b| a + b % 3)
                })
                .collect()
        };
        let jobs: Vec<u64> = (0..50).collect();
        assert_eq!(map(&jobs), jobs);
        assert!(map(&[]).is_empty());
    }
}
