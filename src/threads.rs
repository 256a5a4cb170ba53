//! The worker-thread count of a run: `--threads` of `render` and of `bench`.
//!
//! 0, like leaving the option out, lets rayon choose: `RAYON_NUM_THREADS` if it is set, else one
//! thread per core this process may run on. A count above [`PER_CORE_LIMIT`] threads per such
//! core is lowered to that, with a warning: the image does not depend on the thread count, more
//! threads than cores add only stacks, tile buffers and scheduling, and a pool of many thousands
//! of threads takes minutes to start.

use std::num::NonZeroUsize;

/// Threads per available core beyond which a requested count is lowered.
pub const PER_CORE_LIMIT: usize = 8;

/// The cores this process may run on (its CPU affinity and quota); 1 where that is unknown.
pub fn available_cores() -> usize {
    std::thread::available_parallelism().map_or(1, NonZeroUsize::get)
}

/// The thread count a run starts when `requested` are asked for on `cores` available cores.
pub fn capped(requested: usize, cores: usize) -> usize {
    requested.min(cores.max(1).saturating_mul(PER_CORE_LIMIT))
}

/// Parses `--threads N` for clap: a whole number (0: rayon chooses), lowered to
/// [`PER_CORE_LIMIT`] per available core with a warning on stderr where it asks for more.
pub fn parse_threads(s: &str) -> Result<usize, String> {
    let requested: usize = s
        .parse()
        .map_err(|e: std::num::ParseIntError| e.to_string())?;
    let cores = available_cores();
    let n = capped(requested, cores);
    if n < requested {
        eprintln!(
            "warning: --threads {requested} is more than {PER_CORE_LIMIT} per core this process \
             may run on ({cores}): using {n} threads"
        );
    }
    Ok(n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_beyond_the_limit_are_lowered_and_others_kept() {
        assert_eq!(capped(100_000, 2), 2 * PER_CORE_LIMIT);
        assert_eq!(capped(2 * PER_CORE_LIMIT, 2), 2 * PER_CORE_LIMIT);
        assert_eq!(capped(3, 2), 3);
        assert_eq!(capped(0, 2), 0);
        assert_eq!(capped(usize::MAX, usize::MAX), usize::MAX);
        assert_eq!(capped(5, 0), 5);
    }

    #[test]
    fn parsing_accepts_whole_numbers_only() {
        assert_eq!(parse_threads("0"), Ok(0));
        assert_eq!(parse_threads("1"), Ok(1));
        let most = available_cores() * PER_CORE_LIMIT;
        assert_eq!(parse_threads("100000"), Ok(most.min(100_000)));
        for bad in ["", "-1", "two", "1.5"] {
            assert!(parse_threads(bad).is_err(), "{bad:?}");
        }
    }
}
