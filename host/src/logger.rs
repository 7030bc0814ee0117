//! The FMU's logger and memory callbacks.
//!
//! `fmi2CallbackLogger` is printf-style and variadic. The C shim `c/logger.c`
//! (`fmi_host_logger`) formats the message with `vsnprintf` — a first call into a
//! 512-byte buffer measures it, a longer message is formatted again into a heap
//! buffer of the measured size — and forwards the finished text to `forward`, the
//! first field of the per-instance `LogSink` that the host passes as
//! `componentEnvironment`. The sink keeps the last [`MESSAGE_CAPACITY`] messages
//! with a sequence number, so that a failing call can quote what the FMU logged
//! during it, and optionally echoes them to standard error.
//!
//! `allocateMemory`/`freeMemory` are the C library's `calloc`/`free`, as the
//! standard asks (zero-initialised memory).
//!
//! [`MessageLog`] is that store on its own, with the callback struct that points to
//! it: every [`Instance`](crate::Instance) has one, and a caller of the raw
//! function table ([`Fmu::functions`](crate::Fmu::functions)) can pass its
//! [`callbacks`](MessageLog::callbacks) to `fmi2Instantiate` itself — with any
//! arguments, including ones the typed importer never sends (a wrong GUID, a NULL
//! name, Model Exchange) — and read what the FMU logged per instance.

use std::collections::VecDeque;
use std::ffi::{c_char, c_int, c_void, CStr};
use std::fmt;
use std::sync::Mutex;

use crate::ffi::Fmi2CallbackFunctions;

extern "C" {
    /// The variadic logger of `c/logger.c`.
    fn fmi_host_logger(
        env: *mut c_void,
        instance: *const c_char,
        status: c_int,
        category: *const c_char,
        format: *const c_char,
        ...
    );
    fn calloc(count: usize, size: usize) -> *mut c_void;
    fn free(ptr: *mut c_void);
}

/// Messages kept per instance; older ones are dropped.
pub const MESSAGE_CAPACITY: usize = 256;

/// Which of the FMU's messages are also written to standard error.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Echo {
    /// None: messages are only stored.
    #[default]
    Silent,
    /// Messages with status Warning, Error or Fatal. Discard messages are left out:
    /// a Discard is handled by the host (a smaller step), and quoted in the error if
    /// it ends the run.
    Warnings,
    /// Every message.
    All,
}

/// One message the FMU logged.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LogMessage {
    /// The instance name the FMU passed (normally the one it was instantiated with).
    pub instance: String,
    /// The raw `fmi2Status` the FMU attached (0 OK … 4 Fatal, 5 Pending).
    pub status: c_int,
    /// The category, e.g. `logStatusError` or an FMU-specific one.
    pub category: String,
    /// The formatted text.
    pub message: String,
    /// Position in this instance's message sequence, from 0.
    pub sequence: u64,
}

impl LogMessage {
    /// The status as the standard's name (`"OK"`, `"Warning"`, …).
    pub fn status_name(&self) -> &'static str {
        match self.status {
            0 => "OK",
            1 => "Warning",
            2 => "Discard",
            3 => "Error",
            4 => "Fatal",
            5 => "Pending",
            _ => "unknown status",
        }
    }
}

impl fmt::Display for LogMessage {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "[{}] {} {}: {}",
            self.instance,
            self.status_name(),
            self.category,
            self.message
        )
    }
}

/// The function the C shim calls with the formatted message.
type SinkFn = unsafe extern "C" fn(
    env: *mut c_void,
    instance: *const c_char,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
);

#[derive(Debug, Default)]
struct LogState {
    messages: VecDeque<LogMessage>,
    next_sequence: u64,
}

/// The per-instance `componentEnvironment`. `#[repr(C)]` with the sink function
/// first: that is the layout `c/logger.c` reads (`struct fmi_host_env`).
#[repr(C)]
struct LogSink {
    sink: SinkFn,
    echo: Echo,
    state: Mutex<LogState>,
}

impl fmt::Debug for LogSink {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("LogSink").field("echo", &self.echo).finish()
    }
}

impl LogSink {
    fn new(echo: Echo) -> Self {
        LogSink {
            sink: forward,
            echo,
            state: Mutex::new(LogState::default()),
        }
    }

    fn state(&self) -> std::sync::MutexGuard<'_, LogState> {
        // A panic while holding the lock cannot leave the queue inconsistent.
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The sequence number the next message will get.
    fn next_sequence(&self) -> u64 {
        self.state().next_sequence
    }

    /// Messages with a sequence number `>= from`; if there are none, the last
    /// `fallback` messages.
    fn since_or_last(&self, from: u64, fallback: usize) -> Vec<LogMessage> {
        let new = self.since(from);
        if !new.is_empty() {
            return new;
        }
        let state = self.state();
        let skip = state.messages.len().saturating_sub(fallback);
        state.messages.iter().skip(skip).cloned().collect()
    }

    /// Messages with a sequence number `>= from`.
    fn since(&self, from: u64) -> Vec<LogMessage> {
        let state = self.state();
        state
            .messages
            .iter()
            .filter(|m| m.sequence >= from)
            .cloned()
            .collect()
    }

    /// The stored messages, oldest first.
    fn messages(&self) -> Vec<LogMessage> {
        self.state().messages.iter().cloned().collect()
    }

    /// Remove and return the stored messages, oldest first.
    fn take(&self) -> Vec<LogMessage> {
        self.state().messages.drain(..).collect()
    }

    fn push(&self, instance: String, status: c_int, category: String, message: String) {
        let mut state = self.state();
        let sequence = state.next_sequence;
        state.next_sequence += 1;
        let m = LogMessage {
            instance,
            status,
            category,
            message,
            sequence,
        };
        let echo = match self.echo {
            Echo::Silent => false,
            Echo::Warnings => matches!(m.status, 1 | 3 | 4),
            Echo::All => true,
        };
        if echo {
            eprintln!("{m}");
        }
        if state.messages.len() == MESSAGE_CAPACITY {
            state.messages.pop_front();
        }
        state.messages.push_back(m);
    }
}

/// The messages an FMU instance logs, and the `fmi2CallbackFunctions` that send them
/// here.
///
/// The store is on the heap, so a `MessageLog` may move while an FMU holds the
/// environment pointer of its [`callbacks`](Self::callbacks); it must not be dropped
/// before the `fmi2FreeInstance` of every component instantiated with them. The last
/// [`MESSAGE_CAPACITY`] messages are kept.
///
/// ```
/// use fmi_host::{Echo, MessageLog};
///
/// let log = MessageLog::new(Echo::Silent);
/// let callbacks = log.callbacks();
/// // SAFETY: the logger is the C shim; the environment is `log`'s store, which outlives
/// // the call; the strings are NUL-terminated and the format has one `%d` argument.
/// unsafe {
///     (callbacks.logger.expect("logger"))(
///         callbacks.component_environment,
///         c"a".as_ptr(),
///         1,
///         c"logStatusWarning".as_ptr(),
///         c"%d%% done".as_ptr(),
///         50,
///     );
/// }
/// let m = log.take();
/// assert_eq!((m[0].instance.as_str(), m[0].message.as_str()), ("a", "50% done"));
/// assert!(log.messages().is_empty());
/// ```
#[derive(Debug)]
pub struct MessageLog {
    sink: Box<LogSink>,
}

impl MessageLog {
    /// An empty log; `echo` selects the messages also written to standard error.
    pub fn new(echo: Echo) -> Self {
        MessageLog {
            sink: Box::new(LogSink::new(echo)),
        }
    }

    /// Callbacks for `fmi2Instantiate`: the formatting logger (the C shim), `calloc`
    /// and `free`, no `stepFinished`, and this log as `componentEnvironment`.
    pub fn callbacks(&self) -> Fmi2CallbackFunctions {
        Fmi2CallbackFunctions {
            logger: Some(fmi_host_logger),
            allocate_memory: Some(calloc),
            free_memory: Some(free),
            step_finished: None,
            component_environment: (&*self.sink as *const LogSink).cast_mut().cast(),
        }
    }

    /// The stored messages, oldest first.
    pub fn messages(&self) -> Vec<LogMessage> {
        self.sink.messages()
    }

    /// Remove and return the stored messages, oldest first.
    pub fn take(&self) -> Vec<LogMessage> {
        self.sink.take()
    }

    /// The sequence number the next message will get.
    pub(crate) fn next_sequence(&self) -> u64 {
        self.sink.next_sequence()
    }

    /// Messages with a sequence number `>= from`.
    pub(crate) fn since(&self, from: u64) -> Vec<LogMessage> {
        self.sink.since(from)
    }

    /// Messages with a sequence number `>= from`; if there are none, the last
    /// `fallback` messages.
    pub(crate) fn since_or_last(&self, from: u64, fallback: usize) -> Vec<LogMessage> {
        self.sink.since_or_last(from, fallback)
    }
}

/// Text from a C string that may be NULL.
///
/// # Safety
/// `p` is NULL or a NUL-terminated string valid for the call.
unsafe fn text(p: *const c_char) -> String {
    if p.is_null() {
        String::new()
    } else {
        // SAFETY: per the contract above.
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    }
}

/// Called by `c/logger.c` with the formatted message.
///
/// # Safety
/// `env` is NULL or the `LogSink` the host passed to `fmi2Instantiate` (it lives
/// until after `fmi2FreeInstance`); the strings are NULL or NUL-terminated.
unsafe extern "C" fn forward(
    env: *mut c_void,
    instance: *const c_char,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
) {
    if env.is_null() {
        return;
    }
    // Nothing may unwind into the FMU's C frames.
    let _ = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        // SAFETY: per the function contract.
        let (sink, instance, category, message) = unsafe {
            (
                &*(env as *const LogSink),
                text(instance),
                text(category),
                text(message),
            )
        };
        sink.push(instance, status, category, message);
    }));
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Call the logger of `log`'s callbacks as an FMU would, with one `%s` argument.
    fn log_s(log: &MessageLog, status: c_int, format: &CStr, arg: &CStr) {
        let cb = log.callbacks();
        let logger = cb.logger.expect("MessageLog sets a logger");
        // SAFETY: the shim with `log`'s store as environment; NUL-terminated strings;
        // `format` takes at most one `%s`.
        unsafe {
            logger(
                cb.component_environment,
                c"inst".as_ptr(),
                status,
                c"logAll".as_ptr(),
                format.as_ptr(),
                arg.as_ptr(),
            );
        }
    }

    #[test]
    fn callbacks_format_the_message_and_keep_percent_signs_of_arguments() {
        let log = MessageLog::new(Echo::Silent);
        log_s(&log, 3, c"bad value `%s`", c"%n%n%s");
        log_s(&log, 0, c"100%% %s", c"done");
        let m = log.messages();
        assert_eq!(m.len(), 2);
        assert_eq!(m[0].message, "bad value `%n%n%s`");
        assert_eq!((m[0].status_name(), m[0].sequence), ("Error", 0));
        assert_eq!(m[1].message, "100% done");
        assert_eq!(
            (m[1].instance.as_str(), m[1].category.as_str()),
            ("inst", "logAll")
        );
        // take empties the store; sequence numbers go on.
        assert_eq!(log.take(), m);
        assert!(log.messages().is_empty());
        log_s(&log, 1, c"%s", c"again");
        assert_eq!(log.take()[0].sequence, 2);
    }

    #[test]
    fn long_messages_are_formatted_whole_and_old_ones_dropped_beyond_capacity() {
        let log = MessageLog::new(Echo::Silent);
        // Longer than the shim's 512-byte first buffer: formatted again on the heap.
        let long = std::ffi::CString::new("x".repeat(2000)).expect("no NUL");
        log_s(&log, 0, c"<%s>", &long);
        assert_eq!(log.messages()[0].message.len(), 2002);
        for _ in 0..MESSAGE_CAPACITY {
            log_s(&log, 0, c"%s", c"filler");
        }
        let m = log.take();
        assert_eq!(m.len(), MESSAGE_CAPACITY);
        assert_eq!(m[0].sequence, 1, "the oldest message was dropped");
    }

    #[test]
    fn callbacks_point_at_the_log_wherever_it_moves() {
        let log = MessageLog::new(Echo::Silent);
        let env = log.callbacks().component_environment;
        let moved = Box::new(log);
        assert_eq!(moved.callbacks().component_environment, env);
        assert!(moved.callbacks().step_finished.is_none());
        assert!(moved.callbacks().allocate_memory.is_some());
        assert!(moved.callbacks().free_memory.is_some());
    }
}
