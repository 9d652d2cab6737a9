//! Runs independent jobs on all cores with scoped threads, keeping the
//! results in job order (so the output does not depend on scheduling).

use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

/// `f(job)` for every job, on up to `available_parallelism` threads; the
/// results come back in the jobs' order.
pub(crate) fn map<J: Sync, R: Send>(jobs: &[J], f: impl Fn(&J) -> R + Sync) -> Vec<R> {
    let threads = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(jobs.len())
        .max(1);
    let next = AtomicUsize::new(0);
    let slots: Vec<Mutex<Option<R>>> = jobs.iter().map(|_| Mutex::new(None)).collect();
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(job) = jobs.get(i) else { break };
                    let r = f(job);
                    *slots[i].lock().expect("no job panics while holding a slot") = Some(r);
                }
            });
        }
    });
    slots
        .into_iter()
        .map(|m| {
            m.into_inner()
                .expect("no job panics while holding a slot")
                .expect("every job ran")
        })
        .collect()
}

#[cfg(test)]
mod tests {
    #[test]
    fn results_keep_the_job_order() {
        let jobs: Vec<u64> = (0..50).collect();
        let out = super::map(&jobs, |&j| {
            // Uneven work so that threads finish out of order.
            (0..(50 - j) * 1000).fold(j, |a, b| a.wrapping_add(b % 3))
                - (0..(50 - j) * 1000).fold(0, |a, b| a + b % 3)
        });
        assert_eq!(out, jobs);
        assert!(super::map(&Vec::<u8>::new(), |&j| j).is_empty());
    }
}
