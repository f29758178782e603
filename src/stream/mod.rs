//! Streaming runs into Rerun: the recorder thread, entity layout and blueprint.
//!
//! [`open`] turns the command-line [`StreamArgs`] into a [`RerunObserver`] whose stream goes to
//! any combination of a file (`--save`), a gRPC server viewers connect to (`--serve`, with the
//! bundled web viewer on `--serve-web`), a running viewer (`--connect`) and a freshly spawned
//! one (`--spawn`). The layout of the recording is documented in [`layout`]; [`decode_rrd`]
//! reads a recording back (tests, tools).

pub mod decode;
pub mod grid;
pub mod layout;
mod recorder;
pub mod sinks;
pub mod testing;

use std::net::{IpAddr, SocketAddr, TcpListener};
use std::path::PathBuf;
use std::time::Duration;

use anyhow::{bail, Context as _};

pub use decode::{
    decode_rrd, decode_rrd_bytes, decode_rrd_lenient, EntitySummary, RowSummary, RrdSummary,
};
pub use recorder::{
    ColorBy, PauseHandle, RecorderOptions, RerunObserver, StreamPolicy, StreamStats,
};

use macsph_solver::observe::Observer;

/// Default gRPC port of a Rerun server (the viewer's `--connect` default).
pub const DEFAULT_GRPC_PORT: u16 = 9876;
/// Default port of the bundled web viewer.
pub const DEFAULT_WEB_PORT: u16 = 9090;
/// What `--serve` binds when no address is given.
pub const DEFAULT_SERVE_ADDR: &str = "127.0.0.1:9876";
/// What `--connect` connects to when no URL is given.
pub const DEFAULT_CONNECT_URL: &str = "rerun+http://127.0.0.1:9876/proxy";

/// `on` or `off`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Switch {
    On,
    Off,
}

/// Command-line options that choose where a run's frames go.
#[derive(clap::Args, Clone, Debug)]
pub struct StreamArgs {
    /// Save the recording to this `.rrd` file.
    #[arg(long, value_name = "FILE.rrd", help_heading = "Recording")]
    pub save: Option<PathBuf>,

    /// Serve the recording over gRPC for viewers to connect to
    /// (`rerun --connect rerun+http://HOST:PORT/proxy`). Binds 127.0.0.1:9876 unless given
    /// `--serve=ADDR` (`PORT`, `HOST` or `HOST:PORT`; `0.0.0.0` for other machines).
    #[arg(
        long,
        value_name = "ADDR",
        num_args = 0..=1,
        require_equals = true,
        default_missing_value = DEFAULT_SERVE_ADDR,
        help_heading = "Recording"
    )]
    pub serve: Option<String>,

    /// Also serve the bundled web viewer over HTTP (implies `--serve`), on `--web-port`.
    #[arg(long, help_heading = "Recording")]
    pub serve_web: bool,

    /// Port of the web viewer (0 = any free port).
    #[arg(long, value_name = "PORT", default_value_t = DEFAULT_WEB_PORT, help_heading = "Recording")]
    pub web_port: u16,

    /// Extra browser origin allowed to read the gRPC server (e.g. `http://myhost:9090` when the
    /// web viewer is opened from another machine); repeatable.
    #[arg(long, value_name = "PATTERN", help_heading = "Recording")]
    pub cors_origin: Vec<String>,

    /// Send the recording to a running viewer (`--connect=URL`; default
    /// rerun+http://127.0.0.1:9876/proxy).
    #[arg(
        long,
        value_name = "URL",
        num_args = 0..=1,
        require_equals = true,
        default_missing_value = DEFAULT_CONNECT_URL,
        help_heading = "Recording"
    )]
    pub connect: Option<String>,

    /// Start a local viewer (the `rerun` executable on PATH) and stream to it.
    #[arg(long, help_heading = "Recording")]
    pub spawn: bool,

    /// What the simulation does when the recorder falls behind. Default: `block` when saving
    /// (every frame is kept), `drop-oldest` otherwise (the simulation never waits).
    #[arg(long, value_enum, help_heading = "Recording")]
    pub stream_policy: Option<StreamPolicy>,

    /// Frames that may wait for the recorder.
    #[arg(
        long,
        value_name = "N",
        default_value_t = 4,
        help_heading = "Recording"
    )]
    pub stream_queue: usize,

    /// How much history the gRPC server keeps for viewers that connect late (`2GB`, `25%` of
    /// RAM); the oldest data goes first, static data is never dropped.
    #[arg(
        long,
        value_name = "LIMIT",
        default_value = "25%",
        help_heading = "Recording"
    )]
    pub memory_limit: String,

    /// Velocity arrows (`fluid/velocity`).
    #[arg(long, value_enum, default_value = "on", help_heading = "Recording")]
    pub arrows: Switch,

    /// Draw the arrow of every N-th particle.
    #[arg(
        long,
        value_name = "N",
        default_value_t = 1,
        help_heading = "Recording"
    )]
    pub arrow_stride: usize,

    /// At most this many arrows a frame (the stride grows to fit); 0 = no limit.
    #[arg(
        long,
        value_name = "N",
        default_value_t = 20_000,
        help_heading = "Recording"
    )]
    pub arrow_limit: usize,

    /// Arrow length per unit velocity, seconds.
    #[arg(
        long,
        value_name = "S",
        default_value_t = 0.02,
        help_heading = "Recording"
    )]
    pub arrow_scale: f32,

    /// Colour of the particles: by class (the legend names them) or by speed.
    #[arg(long, value_enum, default_value = "class", help_heading = "Recording")]
    pub color_by: ColorBy,

    /// Top of the speed colour map, m/s (default: the largest speed seen so far).
    #[arg(long, value_name = "M/S", help_heading = "Recording")]
    pub speed_max: Option<f32>,

    /// Attach to each point what the viewer shows on hover: the stable particle id, speed
    /// (m/s, with velocities: arrows on or --color-by speed), the sets it belongs to, and for
    /// SPH, MIXA and MIXB particles density (kg/m³) and pressure (Pa).
    #[arg(
        long,
        value_enum,
        default_value = "on",
        default_missing_value = "on",
        num_args = 0..=1,
        value_name = "on|off",
        help_heading = "Recording"
    )]
    pub point_details: Switch,

    /// Log only every N-th MAC marker (`fluid/mac`), to keep recordings small.
    #[arg(
        long,
        value_name = "N",
        default_value_t = 1,
        help_heading = "Recording"
    )]
    pub mac_stride: usize,

    /// The MAC grid's mid-plane (`grid/slice/…`: cells coloured by pressure, velocity arrows)
    /// and its cell of largest divergence (`grid/max_divergence`), in `mac` and `mixed` runs.
    #[arg(long, value_enum, default_value = "on", help_heading = "Recording")]
    pub mac_slice: Switch,

    /// Show each particle set as a layer `sets/<name>`.
    #[arg(long, help_heading = "Recording")]
    pub show_sets: bool,

    /// Force arrow length per unit acceleration, s².
    #[arg(
        long,
        value_name = "S2",
        default_value_t = 0.02,
        help_heading = "Recording"
    )]
    pub force_scale: f32,

    /// Keep serving this many seconds after the run ends (for viewers still loading).
    #[arg(
        long,
        value_name = "SECONDS",
        default_value_t = 0.0,
        help_heading = "Recording"
    )]
    pub linger: f64,
}

impl Default for StreamArgs {
    fn default() -> Self {
        let r = RecorderOptions::default();
        Self {
            save: None,
            serve: None,
            serve_web: false,
            web_port: DEFAULT_WEB_PORT,
            cors_origin: Vec::new(),
            connect: None,
            spawn: false,
            stream_policy: None,
            stream_queue: r.queue_frames,
            memory_limit: "25%".into(),
            arrows: Switch::On,
            arrow_stride: r.arrow_stride,
            arrow_limit: r.arrow_limit,
            arrow_scale: r.arrow_scale,
            color_by: ColorBy::Class,
            speed_max: None,
            point_details: Switch::On,
            mac_stride: r.mac_stride,
            mac_slice: Switch::On,
            show_sets: false,
            force_scale: r.force_scale,
            linger: 0.0,
        }
    }
}

impl StreamArgs {
    /// Whether any output was asked for.
    pub fn any(&self) -> bool {
        self.save.is_some()
            || self.serve.is_some()
            || self.serve_web
            || self.connect.is_some()
            || self.spawn
    }

    /// The policy in force: the explicit one, else `block` when saving, else `drop-oldest`.
    pub fn policy(&self) -> StreamPolicy {
        self.stream_policy.unwrap_or(if self.save.is_some() {
            StreamPolicy::Block
        } else {
            StreamPolicy::DropOldest
        })
    }

    /// The recorder options these arguments describe.
    pub fn recorder_options(&self) -> anyhow::Result<RecorderOptions> {
        if self.arrow_stride == 0 {
            bail!("--arrow-stride must be at least 1");
        }
        if self.mac_stride == 0 {
            bail!("--mac-stride must be at least 1");
        }
        if self.stream_queue == 0 {
            bail!("--stream-queue must be at least 1");
        }
        if !(self.linger >= 0.0 && self.linger.is_finite()) {
            bail!("--linger must be a non-negative number of seconds");
        }
        if let Some(v) = self.speed_max {
            if !(v > 0.0 && v.is_finite()) {
                bail!("--speed-max must be a positive speed");
            }
        }
        Ok(RecorderOptions {
            policy: self.policy(),
            queue_frames: self.stream_queue,
            arrows: self.arrows == Switch::On,
            arrow_stride: self.arrow_stride,
            arrow_limit: self.arrow_limit,
            arrow_scale: self.arrow_scale,
            color_by: self.color_by,
            speed_max: self.speed_max,
            point_details: self.point_details == Switch::On,
            mac_stride: self.mac_stride,
            mac_slice: self.mac_slice == Switch::On,
            show_sets: self.show_sets,
            force_scale: self.force_scale,
            linger: Duration::from_secs_f64(self.linger),
            // A file is read after the run: metric rows go in long columns. Viewers watching
            // live get them every second.
            live_flush: (self.serve.is_some()
                || self.serve_web
                || self.connect.is_some()
                || self.spawn)
                .then_some(Duration::from_secs(1)),
            ..RecorderOptions::default()
        })
    }
}

/// Parses `--serve`'s address: `PORT`, `HOST`, `HOST:PORT` or `[V6]:PORT`.
pub fn parse_serve_addr(s: &str) -> anyhow::Result<SocketAddr> {
    let s = s.trim();
    if let Ok(port) = s.parse::<u16>() {
        return Ok(SocketAddr::new([127, 0, 0, 1].into(), port));
    }
    if let Ok(ip) = s.parse::<IpAddr>() {
        return Ok(SocketAddr::new(ip, DEFAULT_GRPC_PORT));
    }
    if let Ok(addr) = s.parse::<SocketAddr>() {
        return Ok(addr);
    }
    if s == "localhost" {
        return Ok(SocketAddr::new([127, 0, 0, 1].into(), DEFAULT_GRPC_PORT));
    }
    if let Some(port) = s.strip_prefix("localhost:") {
        let port = port
            .parse::<u16>()
            .with_context(|| format!("bad port in --serve address `{s}`"))?;
        return Ok(SocketAddr::new([127, 0, 0, 1].into(), port));
    }
    bail!("cannot read `{s}` as a --serve address (PORT, IP or IP:PORT)")
}

/// A host to print in URLs for a bound address (the machine's loopback for `0.0.0.0`).
fn url_host(addr: &SocketAddr) -> String {
    match addr.ip() {
        ip if ip.is_unspecified() || ip.is_loopback() => "127.0.0.1".to_owned(),
        IpAddr::V6(ip) => format!("[{ip}]"),
        IpAddr::V4(ip) => ip.to_string(),
    }
}

/// Open the observer the arguments ask for (`None` when no stream was requested).
/// Refuses an unwritable path before the run starts.
pub fn open(args: &StreamArgs) -> anyhow::Result<Option<Box<dyn Observer>>> {
    Ok(open_rerun(args)?.map(|o| Box::new(o) as Box<dyn Observer>))
}

/// [`open`], keeping the concrete type (for its [`RerunObserver::stats`] and pause handle).
pub fn open_rerun(args: &StreamArgs) -> anyhow::Result<Option<RerunObserver>> {
    if !args.any() {
        return Ok(None);
    }
    let opts = args.recorder_options()?;
    let mut sinks: Vec<Box<dyn rerun::sink::LogSink>> = Vec::new();
    let mut keep_alive: Vec<Box<dyn Send>> = Vec::new();

    if let Some(path) = &args.save {
        if path.as_os_str().is_empty() {
            bail!("--save needs a file name");
        }
        if path.is_dir() {
            bail!(
                "cannot save the recording to {}: it is a directory",
                path.display()
            );
        }
        let sink = rerun::sink::FileSink::new(path.clone()).map_err(|e| match e {
            rerun::sink::FileSinkError::CreateFile { source, .. } => {
                anyhow::anyhow!("cannot save the recording to {}: {source}", path.display())
            }
            e => anyhow::anyhow!("cannot save the recording to {}: {e}", path.display()),
        })?;
        sinks.push(Box::new(sink));
    }

    if args.serve.is_some() || args.serve_web {
        let addr = parse_serve_addr(args.serve.as_deref().unwrap_or(DEFAULT_SERVE_ADDR))?;
        // The server binds on its own thread and only logs a failure: find out here.
        TcpListener::bind(addr)
            .map(drop)
            .with_context(|| format!("cannot serve the recording on {addr}"))?;
        let memory_limit = rerun::MemoryLimit::parse(&args.memory_limit)
            .map_err(|e| anyhow::anyhow!("bad --memory-limit `{}`: {e}", args.memory_limit))?;
        let mut cors = args.cors_origin.clone();
        let host = url_host(&addr);
        let url = format!("rerun+http://{host}:{}/proxy", addr.port());
        let server_opts = rerun::ServerOptions {
            memory_limit,
            cors_allowed_origins: Vec::new(),
            ..Default::default()
        };
        if args.serve_web {
            let config = rerun::web_viewer::WebViewerConfig {
                bind_ip: addr.ip().to_string(),
                web_port: args.web_port.into(),
                open_browser: false,
                ..Default::default()
            };
            let web = config.host_web_viewer().with_context(|| {
                format!("cannot serve the web viewer on port {}", args.web_port)
            })?;
            let web_url = web.server_url();
            // The page's own origin must be allowed to read the gRPC server. On loopback the
            // server allows it already; reached from another machine, the page's host is
            // whatever name the browser used, so any host on the web viewer's port is allowed.
            if !addr.ip().is_loopback() {
                let port = web_url.rsplit(':').next().unwrap_or("9090").to_owned();
                cors.push(format!("http://*:{port}"));
            }
            let encoded = url.replace('+', "%2B");
            eprintln!("stream: web viewer at {web_url}/?url={encoded}");
            if addr.ip().is_unspecified() {
                eprintln!(
                    "stream: from another machine, open it with this machine's name in place of \
                     127.0.0.1 (both times)"
                );
            }
            keep_alive.push(Box::new(web));
        }
        let server_opts = rerun::ServerOptions {
            cors_allowed_origins: cors,
            ..server_opts
        };
        let sink = rerun::grpc_server::GrpcServerSink::new(
            &addr.ip().to_string(),
            addr.port(),
            server_opts,
        )
        .with_context(|| format!("cannot serve the recording on {addr}"))?;
        eprintln!("stream: serving on {url} — view it with `rerun --connect {url}`");
        sinks.push(Box::new(sink));
    }

    if let Some(url) = &args.connect {
        let uri = parse_proxy_url(url)?;
        let grpc = rerun::sink::GrpcSink::new(uri);
        sinks.push(Box::new(sinks::NonBlockingSink::new(
            "connected",
            Box::new(grpc),
            256 << 20,
        )));
    }

    if args.spawn {
        let spawned = rerun::spawn(&rerun::SpawnOptions::default()).map_err(|e| {
            anyhow::anyhow!(
                "cannot spawn a Rerun viewer: {e} (is `rerun` on PATH? `pip install \
                 rerun-sdk==0.36.3` provides it)"
            )
        })?;
        let url = format!("rerun+http://127.0.0.1:{}/proxy", spawned.port);
        let grpc = rerun::sink::GrpcSink::new(parse_proxy_url(&url)?);
        sinks.push(Box::new(sinks::NonBlockingSink::new(
            "spawned",
            Box::new(grpc),
            256 << 20,
        )));
    }

    let rec = rerun::RecordingStreamBuilder::new(layout::APP_ID)
        .enabled(true)
        .set_sinks(sinks)
        .context("cannot start the Rerun recording stream")?;
    let mut obs = RerunObserver::new(rec, opts);
    for k in keep_alive {
        obs.keep_alive(k);
    }
    Ok(Some(obs))
}

/// Parses a `rerun+http://HOST:PORT/proxy` URL.
pub fn parse_proxy_url(url: &str) -> anyhow::Result<rerun::external::re_uri::ProxyUri> {
    match url.parse::<rerun::external::re_uri::RedapUri>() {
        Ok(rerun::external::re_uri::RedapUri::Proxy(uri)) => Ok(uri),
        Ok(_) => bail!("`{url}` is not a viewer's proxy URL (rerun+http://HOST:PORT/proxy)"),
        Err(e) => bail!("cannot read `{url}` as a viewer URL (rerun+http://HOST:PORT/proxy): {e}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn serve_addresses() {
        assert_eq!(
            parse_serve_addr("9000").unwrap().to_string(),
            "127.0.0.1:9000"
        );
        assert_eq!(
            parse_serve_addr("0.0.0.0").unwrap().to_string(),
            "0.0.0.0:9876"
        );
        assert_eq!(
            parse_serve_addr("10.0.0.1:1234").unwrap().to_string(),
            "10.0.0.1:1234"
        );
        assert_eq!(
            parse_serve_addr("localhost:5").unwrap().to_string(),
            "127.0.0.1:5"
        );
        assert!(parse_serve_addr("nonsense:x").is_err());
    }

    #[test]
    fn default_policy_follows_outputs() {
        let mut a = StreamArgs::default();
        assert!(!a.any());
        a.serve = Some(DEFAULT_SERVE_ADDR.into());
        assert_eq!(a.policy(), StreamPolicy::DropOldest);
        a.save = Some("x.rrd".into());
        assert_eq!(a.policy(), StreamPolicy::Block);
        a.stream_policy = Some(StreamPolicy::DropOldest);
        assert_eq!(a.policy(), StreamPolicy::DropOldest);
    }

    #[test]
    fn clap_defaults_match_default() {
        use clap::Parser;
        #[derive(clap::Parser)]
        struct Cli {
            #[command(flatten)]
            s: StreamArgs,
            scene: Option<String>,
        }
        let c = Cli::parse_from(["x"]);
        let d = StreamArgs::default();
        assert_eq!(format!("{:?}", c.s), format!("{d:?}"));
        // An optional value never swallows the positional argument.
        let c = Cli::parse_from(["x", "--serve", "scene.toml"]);
        assert_eq!(c.s.serve.as_deref(), Some(DEFAULT_SERVE_ADDR));
        assert_eq!(c.scene.as_deref(), Some("scene.toml"));
        let c = Cli::parse_from(["x", "--serve=0.0.0.0:1", "--connect", "--arrows", "off"]);
        assert_eq!(c.s.serve.as_deref(), Some("0.0.0.0:1"));
        assert_eq!(c.s.connect.as_deref(), Some(DEFAULT_CONNECT_URL));
        assert_eq!(c.s.arrows, Switch::Off);
    }
}
