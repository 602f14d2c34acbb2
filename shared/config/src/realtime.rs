//! `[realtime]`: how the estimator asks the kernel for deterministic timing.

use serde::{Deserialize, Serialize};

use crate::diagnostic::Report;

/// `[realtime]`: optional real-time settings of the estimator process. A setting the system
/// refuses (no privilege, no such CPU) is logged and the process carries on without it; the
/// command line's `--mlockall`, `--sched-fifo`, `--cpu` add to or override these.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RealtimeConfig {
    /// Lock all memory (`mlockall`), so no page fault delays a sample; default false.
    #[serde(default)]
    pub lock_memory: bool,
    /// Run under `SCHED_FIFO` at this priority, 1 to 99; none (normal scheduling) by default.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sched_fifo_priority: Option<u32>,
    /// Pin the estimator to this CPU, 0 to 1023; none by default.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cpu: Option<u32>,
}

impl RealtimeConfig {
    pub(crate) fn validate(&self, report: &mut Report) {
        if let Some(priority) = self.sched_fifo_priority {
            report.check_int("realtime.sched_fifo_priority", u64::from(priority), 1, 99);
        }
        if let Some(cpu) = self.cpu {
            report.check_int("realtime.cpu", u64::from(cpu), 0, 1023);
        }
    }
}
