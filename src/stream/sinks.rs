//! Sink helpers: a gRPC client sink that never blocks the stream.
//!
//! Rerun's gRPC client sink applies back-pressure: while the viewer it points at is absent
//! (still connecting), its queue fills and every further message blocks the stream's
//! forwarding thread — and with it any file sink sharing the stream, and eventually the
//! recorder. [`NonBlockingSink`] puts a byte-bounded queue and a thread of its own in front of
//! such a sink: when the queue is over budget, new messages are dropped (and counted) instead.
//! The first messages — store info, static scene, blueprint — are queued first, so a viewer
//! that turns up late still receives them.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;

use crossbeam_channel::{bounded, unbounded, Receiver, Sender};
use rerun::log::{ChunkBatcherConfig, LogMsg};
use rerun::sink::{LogSink, SinkFlushError};

enum Cmd {
    Msg(LogMsg, u64),
    Flush(Sender<()>),
}

/// Wraps a possibly-blocking sink so that sending never waits (see the module docs).
pub struct NonBlockingSink {
    name: String,
    tx: Option<Sender<Cmd>>,
    queued_bytes: Arc<AtomicU64>,
    budget_bytes: u64,
    dropped: Arc<AtomicU64>,
    warned: AtomicBool,
    done_rx: Receiver<()>,
    worker: Option<JoinHandle<()>>,
    /// How long dropping this sink waits for the inner sink to drain and close.
    close_timeout: Duration,
}

fn msg_bytes(msg: &LogMsg) -> u64 {
    match msg {
        LogMsg::ArrowMsg(_, arrow) => arrow.batch.get_array_memory_size() as u64,
        _ => 256,
    }
}

impl NonBlockingSink {
    /// `budget_bytes` bounds what may wait for the inner sink.
    pub fn new(name: impl Into<String>, inner: Box<dyn LogSink>, budget_bytes: u64) -> Self {
        let (tx, rx) = unbounded::<Cmd>();
        let (done_tx, done_rx) = bounded(1);
        let queued_bytes = Arc::new(AtomicU64::new(0));
        let name = name.into();
        let worker = {
            let queued = queued_bytes.clone();
            std::thread::Builder::new()
                .name(format!("macsph-sink-{name}"))
                .spawn(move || {
                    while let Ok(cmd) = rx.recv() {
                        match cmd {
                            Cmd::Msg(msg, size) => {
                                inner.send(msg);
                                queued.fetch_sub(size, Ordering::Relaxed);
                            }
                            Cmd::Flush(done) => {
                                let _ = inner.flush_blocking(Duration::from_secs(5));
                                let _ = done.send(());
                            }
                        }
                    }
                    drop(inner);
                    let _ = done_tx.send(());
                })
                .ok()
        };
        Self {
            name,
            tx: Some(tx),
            queued_bytes,
            budget_bytes,
            dropped: Arc::default(),
            warned: AtomicBool::new(false),
            done_rx,
            worker,
            close_timeout: Duration::from_secs(10),
        }
    }

    /// Messages dropped so far because the queue was over budget.
    pub fn dropped(&self) -> u64 {
        self.dropped.load(Ordering::Relaxed)
    }
}

impl LogSink for NonBlockingSink {
    fn send(&self, msg: LogMsg) {
        let Some(tx) = self.tx.as_ref() else { return };
        let size = msg_bytes(&msg);
        let queued = self.queued_bytes.load(Ordering::Relaxed);
        if queued > 0 && queued + size > self.budget_bytes {
            self.dropped.fetch_add(1, Ordering::Relaxed);
            if !self.warned.swap(true, Ordering::Relaxed) {
                eprintln!(
                    "stream: the {} viewer is not keeping up (or not there); dropping \
                     messages for it",
                    self.name
                );
            }
            return;
        }
        self.queued_bytes.fetch_add(size, Ordering::Relaxed);
        if tx.send(Cmd::Msg(msg, size)).is_err() {
            self.queued_bytes.fetch_sub(size, Ordering::Relaxed);
        }
    }

    fn flush_blocking(&self, timeout: Duration) -> Result<(), SinkFlushError> {
        let Some(tx) = self.tx.as_ref() else {
            return Ok(());
        };
        let (done_tx, done_rx) = bounded(1);
        tx.send(Cmd::Flush(done_tx))
            .map_err(|_| SinkFlushError::failed(format!("the {} sink has stopped", self.name)))?;
        done_rx
            .recv_timeout(timeout)
            .map_err(|_| SinkFlushError::Timeout)
    }

    fn default_batcher_config(&self) -> ChunkBatcherConfig {
        ChunkBatcherConfig::LOW_LATENCY
    }
}

impl Drop for NonBlockingSink {
    fn drop(&mut self) {
        self.tx = None;
        // A viewer that never came leaves the inner sink blocked; do not wait for it forever.
        if self.done_rx.recv_timeout(self.close_timeout).is_ok() {
            if let Some(w) = self.worker.take() {
                let _ = w.join();
            }
        }
    }
}
