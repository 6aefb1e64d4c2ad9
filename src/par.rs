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

/// `f(k, chunk)` for every `chunk_len`-long chunk of `data` (the last may be shorter), `k`
/// its index, on up to as many threads as the machine has cores: each thread writes its
/// own chunks in place, so nothing is gathered or copied afterwards. Chunks are handed
/// out one at a time. A worker that panics leaves its chunk as it was.
pub fn for_each_chunk_mut<T: Send>(data: &mut [T], chunk_len: usize, f: impl Fn(usize, &mut [T]) + Sync) {
    let chunks: Vec<(usize, &mut [T])> = data.chunks_mut(chunk_len.max(1)).enumerate().collect();
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get()).min(chunks.len());
    if threads < 2 {
        for (k, c) in chunks {
            f(k, c);
        }
        return;
    }
    let queue = std::sync::Mutex::new(chunks.into_iter());
    std::thread::scope(|scope| {
        for _ in 0..threads {
            scope.spawn(|| loop {
                // The lock is held only while taking a chunk.
                let next = match queue.lock() {
                    Ok(mut q) => q.next(),
                    Err(_) => return,
                };
                let Some((k, c)) = next else { return };
                f(k, c);
            });
        }
    });
}

#[cfg(test)]
mod tests {
    #[test]
    fn map_keeps_the_order_and_computes_every_item() {
        let items: Vec<u64> = (0..1000).collect();
        assert_eq!(super::map(&items, |x| x * x), items.iter().map(|x| x * x).collect::<Vec<_>>());
        assert!(super::map(&[] as &[u8], |x| *x).is_empty());
    }

    #[test]
    fn for_each_chunk_mut_writes_every_chunk_in_place() {
        let mut data = vec![0usize; 1003];
        super::for_each_chunk_mut(&mut data, 10, |k, c| {
            for (i, v) in c.iter_mut().enumerate() {
                *v = k * 10 + i;
            }
        });
        assert_eq!(data, (0..1003).collect::<Vec<_>>());
        super::for_each_chunk_mut(&mut [] as &mut [u8], 4, |_, _| unreachable!("no chunk in an empty slice"));
    }
}
