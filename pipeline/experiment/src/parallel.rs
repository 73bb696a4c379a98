//! Work on independent items (homes) spread over the machine's cores, with
//! results in item order: what each item yields depends only on its index,
//! so a run is the same on one core or many.

use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use crate::error::Result;

/// `f(0), f(1), ..., f(count - 1)` on up to as many threads as the
/// machine has cores, each taking the next index when it is free. The
/// results come back in index order; if any fails, the error of the
/// lowest failing index (the one a sequential loop would meet first).
pub(crate) fn map_indices<R: Send>(
    count: usize,
    f: impl Fn(usize) -> Result<R> + Sync,
) -> Result<Vec<R>> {
    let workers = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(count);
    if workers <= 1 {
        return (0..count).map(f).collect();
    }
    let next = AtomicUsize::new(0);
    let slots: Mutex<Vec<Option<Result<R>>>> = Mutex::new((0..count).map(|_| None).collect());
    std::thread::scope(|scope| {
        let handles: Vec<_> = (0..workers)
            .map(|_| {
                scope.spawn(|| {
                    loop {
                        let i = next.fetch_add(1, Ordering::Relaxed);
                        if i >= count {
                            break;
                        }
                        let r = f(i);
                        let failed = r.is_err();
                        slots.lock().unwrap_or_else(|p| p.into_inner())[i] = Some(r);
                        if failed {
                            // Later items cannot change the outcome.
                            next.fetch_max(count, Ordering::Relaxed);
                        }
                    }
                })
            })
            .collect();
        for h in handles {
            h.join().unwrap_or_else(|p| std::panic::resume_unwind(p));
        }
    });
    let slots = slots.into_inner().unwrap_or_else(|p| p.into_inner());
    let mut out = Vec::with_capacity(count);
    for slot in slots {
        match slot {
            Some(r) => out.push(r?),
            // Skipped after an earlier index failed; that error came first.
            None => unreachable!("an index is skipped only after a lower one failed"),
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::ExperimentError;

    #[test]
    fn results_come_in_order_and_the_first_error_wins() {
        let squares = map_indices(50, |i| Ok(i * i)).unwrap();
        assert_eq!(squares, (0..50).map(|i| i * i).collect::<Vec<_>>());
        let failing = map_indices(50, |i| {
            if i % 7 == 3 {
                Err(ExperimentError::Mismatch(format!("item {i}")))
            } else {
                Ok(i)
            }
        });
        assert_eq!(failing.unwrap_err().to_string(), "item 3");
        assert!(map_indices(0, Ok).unwrap().is_empty());
    }
}
