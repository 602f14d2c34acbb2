//! systemd's readiness and watchdog notifications (`sd_notify(3)`), by hand: one datagram to
//! the Unix socket named in `$NOTIFY_SOCKET` (a path, or an abstract name written with a
//! leading `@`). Without the variable (not started by systemd, or not `Type=notify`) every
//! call is a no-op, so the processes call these unconditionally.
//!
//! - [`notify_ready`]: once, when set-up is done (services created, ports being opened).
//! - [`notify_watchdog`]: from the process's own loop tick, so that a hung loop stops the
//!   pings and systemd restarts the process, while a lost input (the loop still turning) is
//!   only reported in health. Cheap to call on every tick: it sends at most one datagram per
//!   quarter of the watchdog interval, and nothing without `$WATCHDOG_USEC`.
//! - [`watchdog_interval`]: `$WATCHDOG_USEC`, when it is meant for this process
//!   (`$WATCHDOG_PID` unset or equal to our pid).
//!
//! The environment is read once, on the first call; the socket is created then too, so the
//! calls after that do not allocate.

use std::ffi::OsStr;
use std::io;
use std::os::unix::ffi::OsStrExt;
use std::os::unix::net::{SocketAddr, UnixDatagram};
use std::sync::OnceLock;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// Where notifications go and how often the watchdog wants a ping; built from the
/// environment by [`Notifier::from_env`], or from given values (tests).
#[derive(Debug)]
pub struct Notifier {
    target: Option<(UnixDatagram, SocketAddr)>,
    watchdog: Option<Duration>,
    /// When this notifier was made; the watchdog's last ping is counted from it.
    epoch: Instant,
    /// ns since `epoch` of the last watchdog ping sent, `u64::MAX` before the first.
    last_ping_ns: AtomicU64,
}

impl Notifier {
    /// From `$NOTIFY_SOCKET`, `$WATCHDOG_USEC` and `$WATCHDOG_PID`. A socket that cannot be
    /// made or a malformed value is logged and taken as absent.
    pub fn from_env() -> Self {
        let socket = std::env::var_os("NOTIFY_SOCKET");
        let usec = std::env::var("WATCHDOG_USEC").ok();
        let pid = std::env::var("WATCHDOG_PID").ok();
        Self::new(
            socket.as_deref(),
            usec.as_deref(),
            pid.as_deref(),
            std::process::id(),
        )
    }

    /// From the variables' values: `socket` as `$NOTIFY_SOCKET`, `watchdog_usec` as
    /// `$WATCHDOG_USEC`, `watchdog_pid` as `$WATCHDOG_PID`, `own_pid` this process's id.
    pub fn new(
        socket: Option<&OsStr>,
        watchdog_usec: Option<&str>,
        watchdog_pid: Option<&str>,
        own_pid: u32,
    ) -> Self {
        let target = socket
            .filter(|s| !s.is_empty())
            .and_then(|s| match open(s) {
                Ok(t) => Some(t),
                Err(e) => {
                    tracing::warn!(
                        "NOTIFY_SOCKET {:?}: {e}; no systemd notifications",
                        s.to_string_lossy()
                    );
                    None
                }
            });
        let for_us = watchdog_pid.is_none_or(|p| p.trim().parse::<u32>().ok() == Some(own_pid));
        let watchdog =
            watchdog_usec
                .filter(|_| for_us)
                .and_then(|u| match u.trim().parse::<u64>() {
                    Ok(0) | Err(_) => {
                        tracing::warn!("WATCHDOG_USEC {u:?} is not a positive number; no watchdog");
                        None
                    }
                    Ok(us) => Some(Duration::from_micros(us)),
                });
        Self {
            target,
            watchdog,
            epoch: Instant::now(),
            last_ping_ns: AtomicU64::new(u64::MAX),
        }
    }

    /// Whether there is a socket to notify.
    pub fn is_enabled(&self) -> bool {
        self.target.is_some()
    }

    /// The watchdog interval systemd asks for, if any.
    pub fn watchdog_interval(&self) -> Option<Duration> {
        self.watchdog
    }

    /// Sends `state` (`KEY=VALUE` lines, `sd_notify(3)`). `Ok(false)` without a socket.
    pub fn notify(&self, state: &str) -> io::Result<bool> {
        let Some((socket, addr)) = &self.target else {
            return Ok(false);
        };
        socket.send_to_addr(state.as_bytes(), addr)?;
        Ok(true)
    }

    /// `READY=1`.
    pub fn ready(&self) -> io::Result<bool> {
        self.notify("READY=1")
    }

    /// `WATCHDOG=1`, at most once per quarter of the watchdog interval; `Ok(false)` when
    /// nothing was sent (no socket, no watchdog, or pinged recently).
    pub fn watchdog(&self) -> io::Result<bool> {
        let (Some(_), Some(interval)) = (&self.target, self.watchdog) else {
            return Ok(false);
        };
        let now_ns = u64::try_from(self.epoch.elapsed().as_nanos()).unwrap_or(u64::MAX - 1);
        let last = self.last_ping_ns.load(Ordering::Relaxed);
        let quarter_ns = u64::try_from((interval / 4).as_nanos()).unwrap_or(u64::MAX);
        if last != u64::MAX && now_ns.saturating_sub(last) < quarter_ns {
            return Ok(false);
        }
        self.last_ping_ns.store(now_ns, Ordering::Relaxed);
        self.notify("WATCHDOG=1")
    }
}

/// The socket and its address: `@name` is an abstract name (Linux), anything else a path.
fn open(socket: &OsStr) -> io::Result<(UnixDatagram, SocketAddr)> {
    let bytes = socket.as_bytes();
    let addr = match bytes.strip_prefix(b"@") {
        Some(name) => abstract_addr(name)?,
        None => SocketAddr::from_pathname(socket)?,
    };
    Ok((UnixDatagram::unbound()?, addr))
}

#[cfg(target_os = "linux")]
fn abstract_addr(name: &[u8]) -> io::Result<SocketAddr> {
    use std::os::linux::net::SocketAddrExt;
    SocketAddr::from_abstract_name(name)
}

#[cfg(not(target_os = "linux"))]
fn abstract_addr(_name: &[u8]) -> io::Result<SocketAddr> {
    Err(io::Error::new(
        io::ErrorKind::Unsupported,
        "abstract socket names are Linux only",
    ))
}

fn global() -> &'static Notifier {
    static NOTIFIER: OnceLock<Notifier> = OnceLock::new();
    NOTIFIER.get_or_init(Notifier::from_env)
}

/// Tells systemd the process is ready (`READY=1`); a no-op without `$NOTIFY_SOCKET`. A failed
/// send is logged, not returned: the process runs on either way (systemd then times it out).
pub fn notify_ready() {
    match global().ready() {
        Ok(true) => tracing::info!("told systemd: ready"),
        Ok(false) => {}
        Err(e) => tracing::warn!("systemd readiness notification failed: {e}"),
    }
}

/// Pings systemd's watchdog (`WATCHDOG=1`), at most once per quarter of its interval; a no-op
/// without `$NOTIFY_SOCKET` and `$WATCHDOG_USEC`. Call it from the loop's tick. A failed send
/// is logged once per run of failures.
pub fn notify_watchdog() {
    static FAILING: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);
    match global().watchdog() {
        Ok(sent) => {
            if sent && FAILING.swap(false, Ordering::Relaxed) {
                tracing::info!("systemd watchdog pings go through again");
            }
        }
        Err(e) => {
            if !FAILING.swap(true, Ordering::Relaxed) {
                tracing::warn!("systemd watchdog ping failed: {e}");
            }
        }
    }
}

/// The watchdog interval systemd set for this process (`$WATCHDOG_USEC`), if any.
pub fn watchdog_interval() -> Option<Duration> {
    global().watchdog_interval()
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn socket_path(tag: &str) -> std::path::PathBuf {
        std::env::temp_dir().join(format!("ins-sd-notify-{tag}-{}", std::process::id()))
    }

    fn receive(socket: &UnixDatagram) -> String {
        socket
            .set_read_timeout(Some(Duration::from_secs(10)))
            .unwrap();
        let mut buf = [0_u8; 256];
        let n = socket.recv(&mut buf).unwrap();
        String::from_utf8_lossy(&buf[..n]).into_owned()
    }

    #[test]
    fn without_the_variables_nothing_is_sent() {
        let n = Notifier::new(None, Some("1000000"), None, 1);
        assert!(!n.is_enabled());
        assert!(!n.ready().unwrap());
        assert!(!n.watchdog().unwrap());
        let empty = Notifier::new(Some(OsStr::new("")), None, None, 1);
        assert!(!empty.is_enabled());
    }

    #[test]
    fn ready_and_watchdog_reach_a_path_socket() {
        let path = socket_path("path");
        let _ = std::fs::remove_file(&path);
        let server = UnixDatagram::bind(&path).unwrap();
        let n = Notifier::new(Some(path.as_os_str()), Some("2000000000"), None, 1);
        assert_eq!(n.watchdog_interval(), Some(Duration::from_secs(2000)));
        assert!(n.ready().unwrap());
        assert_eq!(receive(&server), "READY=1");
        assert!(n.watchdog().unwrap());
        assert_eq!(receive(&server), "WATCHDOG=1");
        // Within a quarter of the interval (500 s) of the first: not sent again.
        assert!(!n.watchdog().unwrap());
        let _ = std::fs::remove_file(&path);
    }

    #[test]
    fn watchdog_pings_again_after_a_quarter_interval() {
        let path = socket_path("again");
        let _ = std::fs::remove_file(&path);
        let server = UnixDatagram::bind(&path).unwrap();
        let n = Notifier::new(Some(path.as_os_str()), Some("40000"), None, 1);
        assert!(n.watchdog().unwrap());
        assert_eq!(receive(&server), "WATCHDOG=1");
        std::thread::sleep(Duration::from_millis(20));
        assert!(n.watchdog().unwrap());
        assert_eq!(receive(&server), "WATCHDOG=1");
        let _ = std::fs::remove_file(&path);
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn abstract_names_start_with_an_at_sign() {
        use std::os::linux::net::SocketAddrExt;
        let name = format!("ins-sd-notify-test-{}", std::process::id());
        let server =
            UnixDatagram::bind_addr(&SocketAddr::from_abstract_name(name.as_bytes()).unwrap())
                .unwrap();
        let n = Notifier::new(Some(OsStr::new(&format!("@{name}"))), None, None, 1);
        assert!(n.ready().unwrap());
        assert_eq!(receive(&server), "READY=1");
        // No WATCHDOG_USEC: no watchdog pings.
        assert!(!n.watchdog().unwrap());
    }

    #[test]
    fn the_watchdog_of_another_pid_is_not_ours() {
        let n = Notifier::new(None, Some("1000000"), Some("42"), 7);
        assert_eq!(n.watchdog_interval(), None);
        let ours = Notifier::new(None, Some("1000000"), Some("7"), 7);
        assert_eq!(ours.watchdog_interval(), Some(Duration::from_secs(1)));
        let bad = Notifier::new(None, Some("soon"), None, 7);
        assert_eq!(bad.watchdog_interval(), None);
    }

    #[test]
    fn a_missing_socket_is_an_error_not_a_panic() {
        let path = socket_path("missing");
        let _ = std::fs::remove_file(&path);
        let n = Notifier::new(Some(path.as_os_str()), None, None, 1);
        assert!(n.ready().is_err());
    }
}
