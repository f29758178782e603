//! `--control ADDR`: the command language over TCP, one command per line, one reply line per
//! command (`ok …` or `error …`). Bound to 127.0.0.1 unless the address names a host. Each
//! client has a thread; at most [`MAX_CLIENTS`] at once. A line longer than
//! [`super::lines::MAX_LINE`] bytes is answered with an error as soon as it passes the limit and
//! skipped to its newline; a client that disconnects mid-line sent nothing.

use std::io::{self, Write};
use std::net::{SocketAddr, TcpListener, TcpStream, ToSocketAddrs};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;

use super::lines::{Line, LineReader, MAX_LINE};
use super::{Remote, Source};

/// Clients served at once; one more is told so and closed.
pub const MAX_CLIENTS: usize = 16;

/// How often idle threads look at the shutdown flag.
const POLL: Duration = Duration::from_millis(50);

/// `PORT`, `:PORT` (both on 127.0.0.1) or `HOST:PORT`.
pub fn parse_addr(text: &str) -> Result<SocketAddr, String> {
    let t = text.trim();
    let port = t.strip_prefix(':').unwrap_or(t);
    if let Ok(p) = port.parse::<u16>() {
        return Ok(SocketAddr::from(([127, 0, 0, 1], p)));
    }
    t.to_socket_addrs()
        .map_err(|e| format!("control address `{text}`: {e}"))?
        .next()
        .ok_or_else(|| format!("control address `{text}` resolves to nothing"))
}

/// The listening port and its threads; dropping it closes the port.
pub struct ControlServer {
    addr: SocketAddr,
    shutdown: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl ControlServer {
    /// Listen on `addr`, queueing commands through `remote`.
    pub fn bind(addr: SocketAddr, remote: Remote) -> io::Result<Self> {
        let listener = TcpListener::bind(addr)?;
        listener.set_nonblocking(true)?;
        let addr = listener.local_addr()?;
        let shutdown = Arc::new(AtomicBool::new(false));
        let stop = shutdown.clone();
        let thread = std::thread::Builder::new()
            .name("control-listen".into())
            .spawn(move || listen(listener, remote, stop))?;
        Ok(Self {
            addr,
            shutdown,
            thread: Some(thread),
        })
    }

    /// The address actually bound (port 0 picks a free one).
    pub fn local_addr(&self) -> SocketAddr {
        self.addr
    }
}

impl Drop for ControlServer {
    fn drop(&mut self) {
        self.shutdown.store(true, Ordering::SeqCst);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

fn listen(listener: TcpListener, remote: Remote, shutdown: Arc<AtomicBool>) {
    let clients = Arc::new(AtomicUsize::new(0));
    while !shutdown.load(Ordering::SeqCst) {
        match listener.accept() {
            Ok((mut stream, peer)) => {
                if clients.load(Ordering::SeqCst) >= MAX_CLIENTS {
                    let _ = writeln!(stream, "error too many clients ({MAX_CLIENTS} connected)");
                    continue;
                }
                clients.fetch_add(1, Ordering::SeqCst);
                let (remote, shutdown, count) = (remote.clone(), shutdown.clone(), clients.clone());
                let spawned = std::thread::Builder::new()
                    .name(format!("control-{peer}"))
                    .spawn(move || {
                        let _ = serve(stream, peer, &remote, &shutdown);
                        count.fetch_sub(1, Ordering::SeqCst);
                    });
                if spawned.is_err() {
                    clients.fetch_sub(1, Ordering::SeqCst);
                }
            }
            Err(e) if e.kind() == io::ErrorKind::WouldBlock => std::thread::sleep(POLL),
            Err(_) => std::thread::sleep(POLL),
        }
    }
}

fn serve(
    stream: TcpStream,
    peer: SocketAddr,
    remote: &Remote,
    shutdown: &AtomicBool,
) -> io::Result<()> {
    stream.set_nonblocking(false)?;
    stream.set_read_timeout(Some(POLL))?;
    stream.set_write_timeout(Some(Duration::from_secs(5)))?;
    let mut out = stream.try_clone()?;
    let mut lines = LineReader::new(stream);
    loop {
        if shutdown.load(Ordering::SeqCst) {
            return Ok(());
        }
        let reply = match lines.next_line() {
            Ok(None) => return Ok(()),
            Ok(Some(Line::Text(l))) if l.trim().is_empty() => continue,
            Ok(Some(Line::Text(l))) => remote.submit(&l, Source::Remote(peer)),
            Ok(Some(Line::TooLong)) => {
                format!("error line longer than {MAX_LINE} bytes: ignored up to its newline")
            }
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut
                ) =>
            {
                continue
            }
            Err(e) => return Err(e),
        };
        writeln!(out, "{reply}")?;
        out.flush()?;
    }
}
