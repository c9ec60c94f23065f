//! When and where a benchmark ran: the times it reports mean little without
//! the date, the processor, the cores, how loaded the machine was and the
//! build. Read from the standard library and, on Linux, `/proc`; what cannot
//! be read is said to be unknown.

use std::time::{Duration, SystemTime, UNIX_EPOCH};

/// A moment of a run and the machine it ran on.
#[derive(Debug, Clone)]
pub struct Machine {
    /// Seconds since the Unix epoch.
    pub at: Duration,
    /// The processor's model name (`/proc/cpuinfo`), if known.
    pub cpu: Option<String>,
    /// Threads the process may run at once.
    pub cores: usize,
    /// The 1-minute load average (`/proc/loadavg`), if known.
    pub load: Option<f64>,
}

impl Machine {
    /// The machine as it is now.
    pub fn now() -> Machine {
        let cpu = std::fs::read_to_string("/proc/cpuinfo").ok().and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, v)| v.trim().to_string())
        });
        let load = std::fs::read_to_string("/proc/loadavg")
            .ok()
            .and_then(|s| s.split_whitespace().next().and_then(|v| v.parse().ok()));
        Machine {
            at: SystemTime::now()
                .duration_since(UNIX_EPOCH)
                .unwrap_or_default(),
            cpu,
            cores: std::thread::available_parallelism().map_or(1, |n| n.get()),
            load,
        }
    }

    /// The moment as `YYYY-MM-DD HH:MM UTC`.
    pub fn utc(&self) -> String {
        utc(self.at.as_secs())
    }

    /// The report's "when and where" line for a run from `self` to `end`.
    pub fn describe(&self, end: &Machine) -> String {
        let load = |m: &Machine| m.load.map_or("unknown".to_string(), |l| format!("{l:.2}"));
        let took = end.at.saturating_sub(self.at).as_secs();
        format!(
            "Run from {} to {} ({} min {} s) on {}, {} cores, load average {} at the start and {} \
             at the end; tomstar {}, {} build.",
            self.utc(),
            &end.utc()[11..],
            took / 60,
            took % 60,
            self.cpu.as_deref().unwrap_or("an unknown processor"),
            self.cores,
            load(self),
            load(end),
            env!("CARGO_PKG_VERSION"),
            if cfg!(debug_assertions) {
                "a debug"
            } else {
                "a release"
            },
        )
    }
}

/// Seconds since the epoch as `YYYY-MM-DD HH:MM UTC` (the proleptic
/// Gregorian calendar, by Howard Hinnant's days-to-civil algorithm).
fn utc(secs: u64) -> String {
    let days = (secs / 86_400) as i64;
    let (hour, minute) = ((secs % 86_400) / 3600, (secs % 3600) / 60);
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!("{year:04}-{month:02}-{day:02} {hour:02}:{minute:02} UTC")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dates_are_the_calendars() {
        assert_eq!(utc(0), "1970-01-01 00:00 UTC");
        // 2000-02-29 12:34 (a leap day in a century leap year).
        assert_eq!(utc(951_827_640), "2000-02-29 12:34 UTC");
        // 2026-12-21 19:05.
        assert_eq!(utc(1_797_879_900), "2026-12-21 19:05 UTC");
    }
}
