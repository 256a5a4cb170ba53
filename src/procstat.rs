//! What Linux's `/proc` says this process has used so far: CPU time (of the calling thread, or of
//! every thread), the time its threads waited for a CPU, minor page faults and peak resident
//! memory. Each reader returns `None` where the kernel does not report the value (another system,
//! `/proc` not mounted). `render --stats` and `info` report them; `bench-accel` times its
//! single-thread tracing by the thread's CPU time.

/// CPU time this thread has run, in seconds (`/proc/thread-self/schedstat`, nanoseconds), so
/// that traversal throughput is not deflated by other processes sharing the cores.
pub fn thread_cpu_seconds() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: u64 = s.split_whitespace().next()?.parse().ok()?;
    Some(ns as f64 * 1e-9)
}

/// CPU time (user + system) of the whole process so far, every thread, in seconds, from
/// `/proc/self/stat` (clock ticks of 1/100 s, the Linux user-space ABI).
pub fn process_cpu_seconds() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the command name (which is in parentheses and may hold spaces).
    let rest = &s[s.rfind(')')? + 1..];
    let mut fields = rest.split_whitespace();
    let utime: u64 = fields.nth(11)?.parse().ok()?;
    let stime: u64 = fields.next()?.parse().ok()?;
    Some((utime + stime) as f64 / 100.0)
}

/// CPU time of this process's live threads, in seconds, summed over
/// `/proc/self/task/*/schedstat` (nanoseconds, where [`process_cpu_seconds`] counts 10 ms
/// ticks). Threads that have ended are not counted, so the difference of two reads is the CPU
/// time spent between them when no thread ended in between (a render's worker threads that
/// live across views).
pub fn live_threads_cpu_seconds() -> Option<f64> {
    Some(live_threads()?.iter().map(|&(_, s, _)| s).sum())
}

/// The seconds this process's live threads have spent runnable but waiting for a CPU (the
/// second field of `/proc/self/task/*/schedstat`, the scheduler's run-queue delay): time lost to
/// other threads and processes on the same cores, which [`live_threads_cpu_seconds`] does not
/// count.
pub fn live_threads_wait_seconds() -> Option<f64> {
    Some(live_threads()?.iter().map(|&(_, _, w)| w).sum())
}

/// Minor page faults of the whole process so far (`minflt` of `/proc/self/stat`): pages
/// touched for the first time (or after being given back to the kernel).
pub fn minor_faults() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/stat").ok()?;
    let rest = &s[s.rfind(')')? + 1..];
    rest.split_whitespace().nth(7)?.parse().ok()
}

/// Each live thread of this process as (thread id, CPU seconds, run-queue wait seconds), from
/// `/proc/self/task`.
fn live_threads() -> Option<Vec<(u64, f64, f64)>> {
    let mut threads = Vec::new();
    for task in std::fs::read_dir("/proc/self/task").ok()? {
        let Ok(task) = task else { continue };
        let Some(tid) = task.file_name().to_str().and_then(|n| n.parse().ok()) else {
            continue;
        };
        // A thread that ended since the listing has no file any more: it counts as nothing.
        let Ok(s) = std::fs::read_to_string(task.path().join("schedstat")) else {
            continue;
        };
        let mut fields = s.split_whitespace();
        let ns = fields.next()?.parse::<u64>().ok()?;
        let wait_ns = fields.next()?.parse::<u64>().ok()?;
        threads.push((tid, ns as f64 * 1e-9, wait_ns as f64 * 1e-9));
    }
    Some(threads)
}

/// Peak resident memory of this process so far, from `/proc/self/status` (`VmHWM`), if known.
pub fn peak_rss_bytes() -> Option<usize> {
    status_bytes("VmHWM:")
}

/// Resident memory of this process now, from `/proc/self/status` (`VmRSS`), if known.
pub fn rss_bytes() -> Option<usize> {
    status_bytes("VmRSS:")
}

/// A `KEY: N kB` line of `/proc/self/status`, in bytes.
fn status_bytes(key: &str) -> Option<usize> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with(key))?;
    let kib: usize = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Instant;

    #[test]
    fn process_cpu_time_grows_with_work() {
        let a = process_cpu_seconds().unwrap();
        let mut x = 0u64;
        let start = Instant::now();
        // Busy until the kernel has counted 30 ms more (ticks are 10 ms), or 20 s have passed.
        while process_cpu_seconds().unwrap() < a + 0.03 && start.elapsed().as_secs() < 20 {
            for _ in 0..10_000 {
                x = std::hint::black_box(x.wrapping_mul(31).wrapping_add(7));
            }
        }
        let b = process_cpu_seconds().unwrap();
        assert!(b >= a + 0.03, "{a} {b}");
    }

    #[test]
    fn minor_faults_count_first_touched_pages() {
        // 64 MiB of fresh pages, each written once: at least one fault per 2 MiB (a huge page)
        // and in practice one per 4 kB page.
        let a = minor_faults().unwrap();
        let mut v = vec![0u8; 64 << 20];
        v.iter_mut().step_by(4096).for_each(|x| *x = 1);
        std::hint::black_box(&v);
        let b = minor_faults().unwrap();
        assert!(b >= a + 32, "{a} {b}");
        assert!(live_threads_wait_seconds().is_some_and(|w| w >= 0.0));
    }

    #[test]
    fn live_threads_cpu_time_counts_another_thread() {
        // A second thread spins until its own CPU clock has counted 20 ms, then sends its id
        // (from the `/proc/thread-self` link, `PID/task/TID`) and waits to be read before it
        // ends. The other tests' threads come and go meanwhile, so the check is on this one
        // thread's entry and on the sum holding it, not on the difference of two sums.
        let (done, read) = (std::sync::mpsc::channel(), std::sync::mpsc::channel::<()>());
        let t = std::thread::spawn(move || {
            let t0 = thread_cpu_seconds().unwrap();
            let mut x = 0u64;
            while thread_cpu_seconds().unwrap() < t0 + 0.02 {
                x = std::hint::black_box(x.wrapping_mul(31).wrapping_add(7));
            }
            let link = std::fs::read_link("/proc/thread-self").unwrap();
            let tid: u64 = link.file_name().unwrap().to_str().unwrap().parse().unwrap();
            done.0.send(tid).unwrap();
            read.1.recv().unwrap();
        });
        let tid = done.1.recv().unwrap();
        let threads = live_threads().unwrap();
        let total = live_threads_cpu_seconds().unwrap();
        read.0.send(()).unwrap();
        t.join().unwrap();
        let spun = threads
            .iter()
            .find(|&&(id, ..)| id == tid)
            .map(|&(_, s, _)| s);
        assert!(spun.is_some_and(|s| s >= 0.02), "{tid} {threads:?}");
        assert!(total >= spun.unwrap(), "{total} {threads:?}");
    }
}
