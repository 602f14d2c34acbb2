//! iceoryx2 set-up shared by the publisher process, the client library and `ins-tap`: the
//! configuration (installation file or prefix), the node (with dead-node cleanup), and the
//! typed pair of a publish-subscribe port and an event port of the same service name.
//!
//! The shared crate `ins-ipc` was not there when this was written; this module keeps to its
//! intended API (`iceoryx2_config`, `create_node`) so that switching is a rename.

use core::time::Duration;

use iceoryx2::port::listener::{Listener, ListenerWaitError};
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::service::builder::event::EventOpenError;
use iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenError;
use ins_config::Iceoryx2Config;
use ins_messages::{Message, MessageError};
use thiserror::Error;

/// Why the iceoryx2 configuration, node or a port could not be set up. The source is
/// iceoryx2's error, rendered, since its error types differ per operation and carry no data.
#[derive(Debug, Error)]
pub enum IpcError {
    /// The iceoryx2 configuration file could not be read.
    #[error("iceoryx2 configuration file {path}: {reason}")]
    ConfigFile {
        /// The file named by `iceoryx2.config_file`.
        path: String,
        /// iceoryx2's error.
        reason: String,
    },
    /// The prefix is not a valid file name part.
    #[error("iceoryx2 prefix {0:?} is not usable (1 to 32 of A-Z a-z 0-9 _ - .)")]
    Prefix(String),
    /// A service name is not valid for iceoryx2.
    #[error("service name {0:?} is not valid for iceoryx2")]
    ServiceName(String),
    /// A node name is not valid for iceoryx2.
    #[error("node name {0:?} is not valid for iceoryx2")]
    NodeName(String),
    /// The service does not exist (yet): its owner has not created it.
    #[error("service {0:?} does not exist (yet)")]
    NoService(String),
    /// iceoryx2 refused an operation (what, and its error).
    #[error("{what}: {reason}")]
    Iceoryx2 {
        /// The operation, e.g. "open service ins/pose".
        what: String,
        /// iceoryx2's error.
        reason: String,
    },
}

impl IpcError {
    /// Wraps an iceoryx2 error with the operation that failed.
    pub fn iceoryx2(what: impl Into<String>, error: impl core::fmt::Debug) -> Self {
        Self::Iceoryx2 {
            what: what.into(),
            reason: format!("{error:?}"),
        }
    }
}

/// The iceoryx2 configuration: from the installation's `iceoryx2.config_file` if set, else
/// iceoryx2's defaults; then `prefix_override`, or else `iceoryx2.prefix`, as `global.prefix`.
pub fn iceoryx2_config(
    cfg: &Iceoryx2Config,
    prefix_override: Option<&str>,
) -> Result<Config, IpcError> {
    let mut config = match &cfg.config_file {
        Some(path) => {
            let text = path.to_string_lossy();
            let file_path = FilePath::new(text.as_bytes()).map_err(|e| IpcError::ConfigFile {
                path: text.to_string(),
                reason: format!("{e:?}"),
            })?;
            Config::from_file(&file_path).map_err(|e| IpcError::ConfigFile {
                path: text.to_string(),
                reason: format!("{e:?}"),
            })?
        }
        None => Config::default(),
    };
    if let Some(prefix) = prefix_override.or(cfg.prefix.as_deref()) {
        config.global.prefix =
            FileName::new(prefix.as_bytes()).map_err(|_| IpcError::Prefix(prefix.to_owned()))?;
    }
    Ok(config)
}

/// A node named `node_name` on `config`, after removing what dead nodes (crashed processes)
/// left behind, so that a crashed earlier run blocks nothing. iceoryx2's own signal handling
/// is kept: a process waiting on a WaitSet returns on SIGINT and SIGTERM.
pub fn create_node(config: &Config, node_name: &str) -> Result<Node<ipc::Service>, IpcError> {
    let name = NodeName::new(node_name).map_err(|_| IpcError::NodeName(node_name.to_owned()))?;
    let node = NodeBuilder::new()
        .name(&name)
        .config(config)
        .create::<ipc::Service>()
        .map_err(|e| IpcError::iceoryx2("create node", e))?;
    let cleanup = node.try_cleanup_dead_nodes();
    if cleanup.cleanups > 0 || cleanup.failed_cleanups > 0 {
        tracing::info!(
            removed = cleanup.cleanups,
            failed = cleanup.failed_cleanups,
            "removed what dead iceoryx2 nodes left behind"
        );
    }
    Ok(node)
}

/// A service name, checked.
pub fn service_name(name: &str) -> Result<ServiceName, IpcError> {
    ServiceName::new(name).map_err(|_| IpcError::ServiceName(name.to_owned()))
}

/// The receiving end of a `T` service: subscriber plus the listener of the event service of
/// the same name, which the sender notifies after publishing.
pub struct Input<T: Message> {
    subscriber: Subscriber<ipc::Service, T, ()>,
    listener: Listener<ipc::Service>,
}

impl<T: Message> core::fmt::Debug for Input<T> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Input").finish_non_exhaustive()
    }
}

/// What a drain of an [`Input`] saw.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Drained {
    /// Payloads that passed `validate()` and were handed on.
    pub accepted: u64,
    /// Payloads that failed `validate()`, dropped.
    pub rejected: u64,
}

impl<T: Message> Input<T> {
    /// Opens the publish-subscribe and event services `name`, which their owner (the one
    /// process that publishes on them) created with its limits, and makes a subscriber with a
    /// buffer of at most `buffer` samples (less if the service allows less) and a listener.
    /// Only the message type is required of the service. [`IpcError::NoService`] when the
    /// owner has not created them yet: try again later.
    pub fn open(node: &Node<ipc::Service>, name: &str, buffer: usize) -> Result<Self, IpcError> {
        let service_name = service_name(name)?;
        let service = node
            .service_builder(&service_name)
            .publish_subscribe::<T>()
            .open()
            .map_err(|e| match e {
                PublishSubscribeOpenError::DoesNotExist => IpcError::NoService(name.to_owned()),
                e => IpcError::iceoryx2(format!("open service {name}"), e),
            })?;
        let buffer = buffer.min(service.static_config().subscriber_max_buffer_size());
        let subscriber = service
            .subscriber_builder()
            .buffer_size(buffer)
            .create()
            .map_err(|e| IpcError::iceoryx2(format!("subscribe to {name}"), e))?;
        let listener = node
            .service_builder(&service_name)
            .event()
            .open()
            .map_err(|e| match e {
                EventOpenError::DoesNotExist => IpcError::NoService(name.to_owned()),
                e => IpcError::iceoryx2(format!("open event service {name}"), e),
            })?
            .listener_builder()
            .create()
            .map_err(|e| IpcError::iceoryx2(format!("listen to {name}"), e))?;
        Ok(Self {
            subscriber,
            listener,
        })
    }

    /// The listener, to attach to a WaitSet.
    pub fn listener(&self) -> &Listener<ipc::Service> {
        &self.listener
    }

    /// Clears the pending events, then takes every sample available, copies it out of shared
    /// memory, validates the copy and hands the valid ones to `on_message`. Events coalesce, so
    /// one wake-up may stand for many samples; draining everything keeps nothing behind.
    pub fn drain(&self, mut on_message: impl FnMut(&T)) -> Result<Drained, IpcError> {
        self.clear_events();
        let mut drained = Drained::default();
        while let Some(message) = self.receive_one()? {
            match message {
                Ok(message) => {
                    drained.accepted += 1;
                    on_message(&message);
                }
                Err(_) => drained.rejected += 1,
            }
        }
        Ok(drained)
    }

    /// Takes the pending events without waiting (they only say "look again").
    pub fn clear_events(&self) {
        // An event that cannot be read changes nothing: the samples are read all the same.
        let _ = self.listener.try_wait(|_| {});
    }

    /// The next sample, copied out of shared memory and validated, or `None` if there is none.
    pub fn receive_one(&self) -> Result<Option<Result<T, MessageError>>, IpcError> {
        let sample = self
            .subscriber
            .receive()
            .map_err(|e| IpcError::iceoryx2("receive", e))?;
        Ok(sample.map(|sample| {
            // Copied once, then checked: the writer could change shared memory under us.
            let message: T = *sample;
            drop(sample);
            message.validate().map(|()| message)
        }))
    }

    /// Waits for an event for at most `timeout`. A signal (SIGCONT after a stop, SIGINT) ends
    /// the wait early without an error: the caller looks again and checks for termination.
    pub fn wait(&self, timeout: Duration) -> Result<(), IpcError> {
        match self.listener.timed_wait(|_| {}, timeout) {
            Ok(_) | Err(ListenerWaitError::InterruptSignal) => Ok(()),
            Err(e) => Err(IpcError::iceoryx2("wait", e)),
        }
    }
}
