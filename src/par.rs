//! Work spread over the machine's cores with scoped threads (no thread-pool crate): texture
//! decoding and mip generation at load, where one core would leave the others idle.

use std::sync::atomic::{AtomicUsize, Ordering};

/// `f` of every item, in the items' order, computed on up to as many threads as the
/// machine has cores (one when there is one item or one core). Items are handed out one
/// at a time, so uneven items (a 4096² texture among 64² ones) still spread. A worker that
/// panics loses its results: those items are computed again here, on this thread, where a
/// panic is the caller's as usual.
pub fn map<T: Sync, R: Send>(items: &[T], f: impl Fn(&T) -> R + Sync) -> Vec<R> {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get()).min(items.len());
    if threads < 2 {
        return items.iter().map(&f).collect();
    }
    let next = AtomicUsize::new(0);
    let mut done: Vec<Option<R>> = std::thread::scope(|scope| {
        let workers: Vec<_> = (0..threads)
            .map(|_| {
                scope.spawn(|| {
                    let mut out = Vec::new();
                    loop {
                        let k = next.fetch_add(1, Ordering::Relaxed);
                        let Some(item) = items.get(k) else { break };
                        out.push((k, f(item)));
                    }
                    out
                })
            })
            .collect();
        let mut done: Vec<Option<R>> = (0..items.len()).map(|_| None).collect();
        for (k, r) in workers.into_iter().filter_map(|w| w.join().ok()).flatten() {
            done[k] = Some(r);
        }
        done
    });
    done.iter_mut().zip(items).map(|(r, item)| r.take().unwrap_or_else(|| f(item))).collect()
}

#[cfg(test)]
mod tests {
    #[test]
    fn map_keeps_the_order_and_computes_every_item() {
        let items: Vec<u64> = (0..1000).collect();
        assert_eq!(super::map(&items, |x| x * x), items.iter().map(|x| x * x).collect::<Vec<_>>());
        assert!(super::map(&[] as &[u8], |x| *x).is_empty());
    }
}
