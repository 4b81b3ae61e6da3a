//! Work split over the machine's cores natively, run in order on wasm32 (no threads there).
//! Results come back in item order whatever the number of threads, so callers' outputs do
//! not depend on it.

/// Number of worker threads to use when the caller does not say: all cores natively, one on
/// wasm32.
pub fn default_threads() -> usize {
    #[cfg(not(target_arch = "wasm32"))]
    {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    }
    #[cfg(target_arch = "wasm32")]
    {
        1
    }
}

/// Maps `f` over `0..count` on up to `threads` threads. `on_done(index, &result)` runs on the
/// calling thread as each result arrives (progress reporting); the returned vector is in
/// index order.
pub fn map_indexed<R, F>(
    count: usize,
    threads: usize,
    f: F,
    on_done: &mut dyn FnMut(usize, &R),
) -> Vec<R>
where
    R: Send,
    F: Fn(usize) -> R + Sync,
{
    #[cfg(not(target_arch = "wasm32"))]
    if threads.clamp(1, count.max(1)) > 1 {
        return map_threaded(count, threads.min(count), &f, on_done);
    }
    #[cfg(target_arch = "wasm32")]
    let _ = threads; // one thread in the browser's worker
    map_sequential(count, &f, on_done)
}

fn map_sequential<R, F: Fn(usize) -> R>(
    count: usize,
    f: &F,
    on_done: &mut dyn FnMut(usize, &R),
) -> Vec<R> {
    (0..count)
        .map(|i| {
            let r = f(i);
            on_done(i, &r);
            r
        })
        .collect()
}

#[cfg(not(target_arch = "wasm32"))]
fn map_threaded<R, F>(
    count: usize,
    threads: usize,
    f: &F,
    on_done: &mut dyn FnMut(usize, &R),
) -> Vec<R>
where
    R: Send,
    F: Fn(usize) -> R + Sync,
{
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::sync::mpsc;
    let next = AtomicUsize::new(0);
    let mut slots: Vec<Option<R>> = (0..count).map(|_| None).collect();
    std::thread::scope(|scope| {
        let (tx, rx) = mpsc::channel::<(usize, R)>();
        for _ in 0..threads {
            let tx = tx.clone();
            let next = &next;
            scope.spawn(move || {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    if i >= count {
                        break;
                    }
                    if tx.send((i, f(i))).is_err() {
                        break;
                    }
                }
            });
        }
        drop(tx);
        for (i, r) in rx {
            on_done(i, &r);
            slots[i] = Some(r);
        }
    });
    // Every index below `count` was claimed exactly once and its result sent before the
    // channel closed, unless a worker panicked (which `scope` re-raises above).
    slots.into_iter().flatten().collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn results_are_in_index_order_for_any_thread_count() {
        for threads in [1, 2, 3, 8] {
            let mut seen = 0;
            let out = map_indexed(17, threads, |i| i * i, &mut |_, _| seen += 1);
            assert_eq!(out, (0..17).map(|i| i * i).collect::<Vec<_>>());
            assert_eq!(seen, 17);
        }
    }
}
