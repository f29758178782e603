//! The panel's page in a real headless Chromium, driven through chromedriver's WebDriver HTTP
//! API (plain HTTP/1.1 and JSON, so the test needs no crate beyond std): load the page against
//! a running `cubes_coarse` scene without its force script, push `cube_a` up with the page's
//! own controls (fields and the Push button), hold `cube_b`'s Hold button (push, then stop),
//! select a new set with its form and another by dragging a box on its side view, and see a
//! refused selection's error on the page, resume with its Resume button, and check from the
//! run's metrics that the cube rose. A screenshot of the page goes to
//! `recordings/panel_browser.png` (not tracked; the README's `recordings/panel.png` is the same
//! page beside `--serve-web`'s viewer).
//!
//! Chromium and chromedriver come from Debian (`apt-get install chromium chromium-driver`;
//! `.ci/run` installs them). Without them the test fails and says so; set
//! `MACSPH_SKIP_BROWSER=1` to skip it knowingly.

mod common;

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

const CHROMIUM: &str = "/usr/bin/chromium";
const CHROMEDRIVER: &str = "/usr/bin/chromedriver";
/// The WebDriver name of an element reference.
const ELEMENT: &str = "element-6066-11e4-a52e-4f735466cecf";
/// Steps of the run: about 0.4 s of simulated time.
const STEPS: &str = "1200";

/// Kills a child process (one this test started) when dropped.
struct Guard(Child);
impl Drop for Guard {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// One HTTP/1.1 request; returns (status, body).
fn http(addr: SocketAddr, method: &str, path: &str, body: Option<&str>) -> (u16, String) {
    let mut s = TcpStream::connect(addr).unwrap_or_else(|e| panic!("{addr}: {e}"));
    s.set_read_timeout(Some(Duration::from_secs(120))).unwrap();
    let body = body.unwrap_or("");
    let req = format!(
        "{method} {path} HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n\
         Content-Length: {}\r\nConnection: close\r\n\r\n{body}",
        body.len()
    );
    s.write_all(req.as_bytes()).unwrap();
    // Read the head, then exactly the body it announces: chromedriver may keep the
    // connection open whatever the request asked.
    let mut out = Vec::new();
    let mut buf = [0u8; 65536];
    let head_end = loop {
        if let Some(k) = out.windows(4).position(|w| w == b"\r\n\r\n") {
            break k + 4;
        }
        let n = s.read(&mut buf).unwrap();
        assert!(n > 0, "{addr} closed before answering {method} {path}");
        out.extend_from_slice(&buf[..n]);
    };
    let head = String::from_utf8_lossy(&out[..head_end]).to_ascii_lowercase();
    let status = head
        .split(' ')
        .nth(1)
        .and_then(|c| c.parse().ok())
        .unwrap_or(0);
    let length = head.lines().find_map(|l| {
        l.strip_prefix("content-length:")
            .and_then(|v| v.trim().parse::<usize>().ok())
    });
    let chunked = head.contains("transfer-encoding: chunked");
    loop {
        let body = &out[head_end..];
        let done = match length {
            Some(n) => body.len() >= n,
            None if chunked => body.ends_with(b"0\r\n\r\n"),
            None => false,
        };
        if done {
            break;
        }
        let n = s.read(&mut buf).unwrap();
        if n == 0 {
            break;
        }
        out.extend_from_slice(&buf[..n]);
    }
    let rest = String::from_utf8_lossy(&out[head_end..]).to_string();
    let rest = if chunked { dechunk(&rest) } else { rest };
    (status, rest)
}

fn dechunk(mut s: &str) -> String {
    let mut out = String::new();
    while let Some((size, rest)) = s.split_once("\r\n") {
        let n = usize::from_str_radix(size.trim(), 16).unwrap_or(0);
        if n == 0 || rest.len() < n {
            break;
        }
        out.push_str(&rest[..n]);
        s = rest[n..].trim_start_matches("\r\n");
    }
    out
}

/// A JSON string literal.
fn json(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// The string after `"key":"` in a JSON text, unescaped (enough for WebDriver's answers).
fn string_after(text: &str, key: &str) -> Option<String> {
    let start = text.find(&format!("\"{key}\":\""))? + key.len() + 4;
    let mut out = String::new();
    let mut chars = text[start..].chars();
    while let Some(c) = chars.next() {
        match c {
            '"' => return Some(out),
            '\\' => match chars.next()? {
                'n' => out.push('\n'),
                'u' => {
                    let hex: String = chars.by_ref().take(4).collect();
                    out.push(char::from_u32(u32::from_str_radix(&hex, 16).ok()?)?);
                }
                c => out.push(c),
            },
            c => out.push(c),
        }
    }
    None
}

struct Driver {
    addr: SocketAddr,
    session: String,
}

impl Driver {
    fn call(&self, method: &str, path: &str, body: Option<&str>) -> String {
        let path = format!("/session/{}{path}", self.session);
        let (status, text) = http(self.addr, method, &path, body);
        assert_eq!(status, 200, "WebDriver {method} {path}: {text}");
        text
    }
    /// Run `script` (a function body) in the page; its result as a string.
    fn eval(&self, script: &str) -> String {
        let body = format!("{{\"script\":{},\"args\":[]}}", json(script));
        let text = self.call("POST", "/execute/sync", Some(&body));
        string_after(&text, "value").unwrap_or_default()
    }
    fn find(&self, css: &str) -> String {
        let body = format!("{{\"using\":\"css selector\",\"value\":{}}}", json(css));
        let text = self.call("POST", "/element", Some(&body));
        string_after(&text, ELEMENT).unwrap_or_else(|| panic!("no element `{css}`: {text}"))
    }
    /// Replace an input's text as a person would: clear it, type.
    fn type_into(&self, css: &str, text: &str) {
        let e = self.find(css);
        self.call("POST", &format!("/element/{e}/clear"), Some("{}"));
        let body = format!("{{\"text\":{}}}", json(text));
        self.call("POST", &format!("/element/{e}/value"), Some(&body));
    }
    fn click(&self, css: &str) {
        let e = self.find(css);
        self.call("POST", &format!("/element/{e}/click"), Some("{}"));
    }
    /// Wait (up to `tries` × 100 ms) until `script` returns "yes".
    fn wait_for(&self, what: &str, script: &str, tries: usize) {
        for _ in 0..tries {
            if self.eval(script) == "yes" {
                return;
            }
            std::thread::sleep(Duration::from_millis(100));
        }
        panic!(
            "the page never showed {what}; its state line: {}",
            self.eval("return document.getElementById('state').textContent")
        );
    }
}

/// `cubes_coarse.toml` without its `[[force]]` script, so only the page moves the cubes.
fn scene_without_script(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(common::repo("scenes/cubes_coarse.toml")).unwrap();
    let mut out = String::new();
    let mut in_force = false;
    for line in text.lines() {
        if line.starts_with('[') {
            in_force = line.trim() == "[[force]]";
        }
        if !in_force {
            out.push_str(line);
            out.push('\n');
        }
    }
    assert!(!out.contains("[[force]]") && out.contains("cube_a"));
    let path = dir.join("cubes_unscripted.toml");
    std::fs::write(&path, out).unwrap();
    path
}

fn column(csv: &str, name: &str) -> Vec<f64> {
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let k = head
        .iter()
        .position(|h| *h == name)
        .unwrap_or_else(|| panic!("no column {name} in {head:?}"));
    lines
        .map(|l| l.split(',').nth(k).unwrap().parse().unwrap())
        .collect()
}

fn decode_base64(s: &str) -> Vec<u8> {
    let val = |c: u8| match c {
        b'A'..=b'Z' => Some(c - b'A'),
        b'a'..=b'z' => Some(c - b'a' + 26),
        b'0'..=b'9' => Some(c - b'0' + 52),
        b'+' => Some(62),
        b'/' => Some(63),
        _ => None,
    };
    let (mut out, mut acc, mut bits) = (Vec::new(), 0u32, 0);
    for v in s.bytes().filter_map(val) {
        acc = (acc << 6) | v as u32;
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
        }
    }
    out
}

#[test]
fn the_page_pushes_a_cube_in_a_real_browser() {
    if std::env::var_os("MACSPH_SKIP_BROWSER").is_some() {
        eprintln!("panel_browser: skipped (MACSPH_SKIP_BROWSER is set)");
        return;
    }
    for tool in [CHROMIUM, CHROMEDRIVER] {
        assert!(
            Path::new(tool).exists(),
            "{tool} is missing: this test drives the panel in a real headless Chromium. Install \
             it with `apt-get install chromium chromium-driver` (.ci/run does), or set \
             MACSPH_SKIP_BROWSER=1 to skip this test"
        );
    }
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("panel_browser");
    std::fs::create_dir_all(&dir).unwrap();
    let scene = scene_without_script(&dir);
    let metrics = dir.join("metrics.csv");

    let mut run = Command::new(env!("CARGO_BIN_EXE_macsph"))
        .args([
            "run",
            scene.to_str().unwrap(),
            "--panel=0",
            "--paused",
            "--quiet",
        ])
        .args(["--steps", STEPS, "--metrics", metrics.to_str().unwrap()])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Kept open to the end: the run writes to it.
    let mut err = BufReader::new(run.stderr.take().expect("piped stderr"));
    let mut url = String::new();
    let mut line = String::new();
    while url.is_empty() {
        line.clear();
        assert!(err.read_line(&mut line).unwrap() > 0, "the run ended early");
        if let Some(u) = line.trim().strip_prefix("panel: ") {
            url = u.to_string();
        }
    }
    let run = Guard(run);

    let port = free_port();
    let driver = Guard(
        Command::new(CHROMEDRIVER)
            .arg(format!("--port={port}"))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );
    let addr = SocketAddr::from(([127, 0, 0, 1], port));
    let mut ready = false;
    for _ in 0..100 {
        if TcpStream::connect(addr).is_ok() && http(addr, "GET", "/status", None).0 == 200 {
            ready = true;
            break;
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    assert!(ready, "chromedriver did not start on port {port}");
    let caps = format!(
        "{{\"capabilities\":{{\"alwaysMatch\":{{\"goog:chromeOptions\":{{\"binary\":{},\
         \"args\":[\"--headless=new\",\"--no-sandbox\",\"--disable-gpu\",\
         \"--disable-dev-shm-usage\",\"--window-size=1280,1500\"]}}}}}}}}",
        json(CHROMIUM)
    );
    let (status, text) = http(addr, "POST", "/session", Some(&caps));
    assert_eq!(status, 200, "no browser session: {text}");
    let d = Driver {
        addr,
        session: string_after(&text, "sessionId").expect("a session id"),
    };
    d.call("POST", "/url", Some(&format!("{{\"url\":{}}}", json(&url))));

    d.wait_for(
        "the paused run and cube_a's row",
        "const s = window.macsphPanel.status; return s && s.paused && \
         document.getElementById('set-cube_a') ? 'yes' : 'no'",
        300,
    );
    let row = "#set-cube_a";
    d.type_into(&format!("{row} .dx"), "0");
    d.type_into(&format!("{row} .dy"), "1");
    d.type_into(&format!("{row} .dz"), "0");
    d.type_into(&format!("{row} .mag"), "30");
    d.type_into(&format!("{row} .dur"), "0.15");
    d.click(&format!("{row} .push"));
    d.wait_for(
        "the reply to its push",
        "return window.macsphPanel.replies.length > 0 ? 'yes' : 'no'",
        300,
    );
    let reply = d.eval("return window.macsphPanel.replies[0].reply");
    assert!(
        reply.starts_with("ok force on `cube_a`: [0.0, 30.0, 0.0] m/s² until t = 0.15 s"),
        "{reply}"
    );
    d.wait_for(
        "the force in cube_a's row",
        "return document.querySelector('#set-cube_a .force').textContent.includes('30.00') \
         ? 'yes' : 'no'",
        300,
    );
    // Hold to push: pressed, held, released; the page pushes, then stops.
    let hold = d.find("#set-cube_b .hold");
    let actions = format!(
        "{{\"actions\":[{{\"type\":\"pointer\",\"id\":\"mouse\",\"parameters\":\
         {{\"pointerType\":\"mouse\"}},\"actions\":[{{\"type\":\"pointerMove\",\
         \"origin\":{{\"{ELEMENT}\":\"{hold}\"}},\"x\":0,\"y\":0}},{{\"type\":\
         \"pointerDown\",\"button\":0}},{{\"type\":\"pause\",\"duration\":300}},\
         {{\"type\":\"pointerUp\",\"button\":0}}]}}]}}"
    );
    d.call("POST", "/actions", Some(&actions));
    d.wait_for(
        "the push and the stop of a hold",
        "return window.macsphPanel.replies.length >= 3 ? 'yes' : 'no'",
        300,
    );
    let held =
        d.eval("return window.macsphPanel.replies.slice(1, 3).map(r => r.reply).join('\\n')");
    assert!(
        held.starts_with("ok force on `cube_b`: [0.0, 15.0, 0.0] m/s² until stopped\n")
            && held.ends_with("ok stopped the force on `cube_b`"),
        "{held}"
    );

    // A selection typed into the page's form, then one the run refuses: the page shows its
    // error, in red.
    for (field, v) in [("x0", "0.4"), ("y0", "0.12"), ("z0", "0.02")]
        .into_iter()
        .chain([("x1", "0.52"), ("y1", "0.24"), ("z1", "0.14")])
    {
        d.type_into(&format!("#sel-{field}"), v);
    }
    d.type_into("#sel-name", "picked");
    d.click("#select");
    d.wait_for(
        "the new set's row",
        "return document.getElementById('set-picked') ? 'yes' : 'no'",
        300,
    );
    // A box dragged on the side view (x, y): 200 px a metre there (1 m of height in 200 px),
    // the container's corner 10 px in; the drag from (0.1, 0.05) m to (0.3, 0.2) m, as offsets
    // from the canvas's centre (180, 110); z keeps its typed extent.
    let side = d.find("#side");
    let drag = format!(
        "{{\"actions\":[{{\"type\":\"pointer\",\"id\":\"mouse\",\"parameters\":\
         {{\"pointerType\":\"mouse\"}},\"actions\":[{{\"type\":\"pointerMove\",\
         \"origin\":{{\"{ELEMENT}\":\"{side}\"}},\"x\":-150,\"y\":90}},{{\"type\":\
         \"pointerDown\",\"button\":0}},{{\"type\":\"pointerMove\",\"origin\":{{\
         \"{ELEMENT}\":\"{side}\"}},\"x\":-110,\"y\":60,\"duration\":100}},\
         {{\"type\":\"pointerUp\",\"button\":0}}]}}]}}"
    );
    d.call("POST", "/actions", Some(&drag));
    let corners: Vec<f64> = ["x0", "y0", "z0", "x1", "y1", "z1"]
        .iter()
        .map(|f| {
            d.eval(&format!("return document.getElementById('sel-{f}').value"))
                .parse()
                .unwrap_or(f64::NAN)
        })
        .collect();
    let want = [0.1, 0.05, 0.02, 0.3, 0.2, 0.14];
    assert!(
        corners.iter().zip(want).all(|(c, w)| (c - w).abs() < 0.011),
        "the dragged box {corners:?}, not about {want:?}"
    );
    d.type_into("#sel-name", "dragged");
    d.click("#select");
    d.wait_for(
        "the dragged set's reply",
        "return window.macsphPanel.replies.length >= 5 ? 'yes' : 'no'",
        300,
    );
    d.type_into("#sel-name", "cube_a");
    d.click("#select");
    d.wait_for(
        "the refusal",
        "return window.macsphPanel.replies.length >= 6 ? 'yes' : 'no'",
        300,
    );
    let picked = d.eval("return window.macsphPanel.replies[3].reply");
    assert!(picked.starts_with("ok set `picked`: "), "{picked}");
    let dragged = d.eval("return window.macsphPanel.replies[4].reply");
    assert!(dragged.starts_with("ok set `dragged`: "), "{dragged}");
    let refused = d.eval(
        "const li = document.querySelector('#log li.error'); return li ? li.textContent : ''",
    );
    assert!(
        refused.contains("error a set named `cube_a` exists already"),
        "the page shows the refusal in red: `{refused}`"
    );
    d.click("#resume");
    d.wait_for(
        "the cube rising",
        "const s = window.macsphPanel.status; const c = s && s.sets.find(x => x.name === \
         'cube_a'); return c && c.centre_y > 0.3 ? 'yes' : 'no'",
        1200,
    );
    let shot = d.call("GET", "/screenshot", None);
    let png = decode_base64(&string_after(&shot, "value").expect("a screenshot"));
    assert!(png.starts_with(b"\x89PNG"), "the screenshot is not a PNG");
    let out = common::repo("recordings/panel_browser.png");
    std::fs::write(&out, &png).unwrap();
    let replies =
        d.eval("return window.macsphPanel.replies.map(r => r.line + ' -> ' + r.reply).join('\\n')");
    let _ = http(addr, "DELETE", &format!("/session/{}", d.session), None);
    drop(driver);

    let mut run = run;
    let status = run.0.wait().unwrap();
    drop(err);
    assert!(
        status.success(),
        "the run failed; the page's replies:\n{replies}"
    );
    let csv = std::fs::read_to_string(&metrics).unwrap();
    let y = column(&csv, "set_cube_a_y");
    assert_eq!(y.len(), STEPS.parse::<usize>().unwrap());
    let rise = y[y.len() - 1] - y[0];
    assert!(
        rise > 0.1,
        "cube_a rose {rise} m: the page's push did not move it; replies:\n{replies}"
    );
    let other = column(&csv, "set_cube_b_y");
    assert!(
        (other[other.len() - 1] - other[0]).abs() < rise / 4.0,
        "cube_b moved as much as cube_a: the push was not on cube_a alone"
    );
}
