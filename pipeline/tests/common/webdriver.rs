//! A small synchronous WebDriver client (W3C protocol over HTTP/1.1 on
//! loopback) for Debian's `chromedriver` driving headless `chromium`: enough
//! to load a page, run script, send key presses, click and take screenshots.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::{Value, json};

/// The browser and driver this machine has, if any.
pub fn find() -> Option<(String, String)> {
    let exists = |p: &str| std::path::Path::new(p).exists();
    let browser = ["/usr/bin/chromium", "/usr/bin/chromium-browser"]
        .into_iter()
        .find(|p| exists(p))?;
    let driver = ["/usr/bin/chromedriver", "/usr/lib/chromium/chromedriver"]
        .into_iter()
        .find(|p| exists(p))?;
    Some((browser.into(), driver.into()))
}

/// What a browser test needs: Chromium, its driver, and the client's wasm
/// built beside the target folder of `exe` (the `homeseek` binary under
/// test); or why it cannot run.
pub fn prerequisites(exe: &str) -> Result<(String, String, std::path::PathBuf), String> {
    let (browser, driver) =
        find().ok_or("no chromium and chromedriver (apt-get install chromium chromium-driver)")?;
    let wasm = std::path::Path::new(exe)
        .parent()
        .and_then(std::path::Path::parent)
        .ok_or("the binary has no target folder")?
        .join("wasm32-unknown-unknown/release/homeseek_client.wasm");
    if !wasm.exists() {
        return Err(format!(
            "no {} (cargo build --release -p homeseek-client --target wasm32-unknown-unknown)",
            wasm.display()
        ));
    }
    Ok((browser, driver, wasm))
}

/// Says loudly that the browser test `what` skipped and why; under
/// `CI=true` it fails instead.
pub fn skip(what: &str, why: &str) {
    if std::env::var("CI").as_deref() == Ok("true") {
        panic!("{what} cannot run in CI: {why}");
    }
    eprintln!(
        "\n!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!\n\
         !!! SKIPPED {what}: {why}\n\
         !!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!\n"
    );
}

/// The WebDriver key for an action (the page's bindings).
pub fn key(a: homeseek_tasks::Action) -> &'static str {
    use homeseek_tasks::Action;
    match a {
        Action::MoveForward => "w",
        Action::MoveBackward => "s",
        Action::TurnLeft => "a",
        Action::TurnRight => "\u{E014}", // → (D is the other binding)
        Action::LookUp => "\u{E013}",
        Action::LookDown => "\u{E015}",
        Action::GrabRelease => " ",
        other => panic!("{other:?} has no key"),
    }
}

/// A headless Chromium session; the driver is killed on drop.
pub struct Browser {
    driver: Child,
    port: u16,
    session: String,
    _profile: tempdir::Dir,
}

mod tempdir {
    /// A folder removed on drop.
    pub struct Dir(pub std::path::PathBuf);
    impl Drop for Dir {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

impl Browser {
    /// Starts chromedriver on a free loopback port and a headless session
    /// with a fresh profile (the flags this machine's closed network needs).
    pub fn launch(browser: &str, driver: &str, width: u32, height: u32) -> Browser {
        let port = free_port();
        let child = Command::new(driver)
            .arg(format!("--port={port}"))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("starting chromedriver");
        let profile = tempdir::Dir(std::env::temp_dir().join(format!("homeseek-chromium-{port}")));
        let mut b = Browser {
            driver: child,
            port,
            session: String::new(),
            _profile: profile,
        };
        let t0 = Instant::now();
        while TcpStream::connect(("127.0.0.1", port)).is_err() {
            assert!(
                t0.elapsed() < Duration::from_secs(20),
                "chromedriver did not start"
            );
            std::thread::sleep(Duration::from_millis(50));
        }
        let args = [
            "--headless=new".to_string(),
            "--no-sandbox".into(),
            "--disable-gpu".into(),
            "--disable-quic".into(),
            "--no-first-run".into(),
            "--disable-background-networking".into(),
            "--disable-component-update".into(),
            "--disable-sync".into(),
            "--disable-dev-shm-usage".into(),
            format!("--window-size={width},{height}"),
            format!("--user-data-dir={}", b._profile.0.display()),
        ];
        let caps = json!({ "capabilities": { "alwaysMatch": {
            "browserName": "chrome",
            "goog:chromeOptions": { "binary": browser, "args": args },
        }}});
        let v = b.request("POST", "/session", Some(caps));
        b.session = v["sessionId"].as_str().expect("a session id").to_string();
        b
    }

    fn request(&self, method: &str, path: &str, body: Option<Value>) -> Value {
        let body = body.map(|b| b.to_string()).unwrap_or_default();
        let mut s =
            TcpStream::connect(("127.0.0.1", self.port)).expect("connecting to chromedriver");
        s.set_read_timeout(Some(Duration::from_secs(120))).unwrap();
        write!(
            s,
            "{method} {path} HTTP/1.1\r\nHost: 127.0.0.1:{}\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{body}",
            self.port,
            body.len()
        )
        .unwrap();
        let (status, bytes) = read_response(s);
        let v: Value = serde_json::from_slice(&bytes).unwrap_or(Value::Null);
        assert!(status < 300, "WebDriver {method} {path}: {status} {v}");
        v["value"].clone()
    }

    fn path(&self, rest: &str) -> String {
        format!("/session/{}{rest}", self.session)
    }

    /// Loads `url`.
    pub fn goto(&self, url: &str) {
        self.request("POST", &self.path("/url"), Some(json!({ "url": url })));
    }

    /// Runs `script` (a function body; `arguments` are `args`), returns its value.
    pub fn eval(&self, script: &str, args: Value) -> Value {
        self.request(
            "POST",
            &self.path("/execute/sync"),
            Some(json!({ "script": script, "args": args })),
        )
    }

    /// Polls `script` until it returns something truthy, or panics naming
    /// `what` with the page's state after `timeout`.
    pub fn wait_for(&self, what: &str, script: &str, timeout: Duration) -> Value {
        let t0 = Instant::now();
        loop {
            let v = self.eval(script, json!([]));
            if !(v.is_null() || v == false || v == 0) {
                return v;
            }
            if t0.elapsed() > timeout {
                let state = self.eval("return JSON.stringify(window.homeseek ?? null)", json!([]));
                let error = self.eval(
                    "return document.getElementById('error')?.textContent",
                    json!([]),
                );
                panic!("timed out waiting for {what}; page state {state}, error {error}");
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// Presses and releases `key` (a character, or a WebDriver key code
    /// such as `"\u{E012}"` for ←).
    pub fn tap(&self, key: &str) {
        self.request(
            "POST",
            &self.path("/actions"),
            Some(
                json!({ "actions": [{ "type": "key", "id": "keyboard", "actions": [
                    { "type": "keyDown", "value": key }, { "type": "keyUp", "value": key },
                ]}]}),
            ),
        );
    }

    /// Holds `key` down for `ms` milliseconds, then releases it.
    pub fn hold(&self, key: &str, ms: u64) {
        self.request(
            "POST",
            &self.path("/actions"),
            Some(
                json!({ "actions": [{ "type": "key", "id": "keyboard", "actions": [
                    { "type": "keyDown", "value": key },
                    { "type": "pause", "duration": ms },
                    { "type": "keyUp", "value": key },
                ]}]}),
            ),
        );
    }

    /// Clicks the element `css` selects.
    pub fn click(&self, css: &str) {
        let e = self.request(
            "POST",
            &self.path("/element"),
            Some(json!({ "using": "css selector", "value": css })),
        );
        let id = e
            .as_object()
            .and_then(|m| m.values().next())
            .and_then(Value::as_str)
            .expect("an element id")
            .to_string();
        self.request(
            "POST",
            &self.path(&format!("/element/{id}/click")),
            Some(json!({})),
        );
    }

    /// A PNG of the window.
    pub fn screenshot(&self) -> Vec<u8> {
        let v = self.request("GET", &self.path("/screenshot"), None);
        base64_decode(v.as_str().expect("base64 PNG"))
    }
}

impl Drop for Browser {
    fn drop(&mut self) {
        if !self.session.is_empty() {
            let path = self.path("");
            let _ = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                self.request("DELETE", &path, None);
            }));
        }
        let _ = self.driver.kill();
        let _ = self.driver.wait();
    }
}

/// Reads an HTTP/1.1 response: (status, body), Content-Length or chunked.
pub fn read_response(s: TcpStream) -> (u16, Vec<u8>) {
    let mut r = BufReader::new(s);
    let mut line = String::new();
    r.read_line(&mut line).unwrap();
    let status: u16 = line
        .split(' ')
        .nth(1)
        .and_then(|c| c.parse().ok())
        .unwrap_or(0);
    let (mut len, mut chunked) = (None, false);
    loop {
        line.clear();
        r.read_line(&mut line).unwrap();
        let l = line.trim_end();
        if l.is_empty() {
            break;
        }
        let lower = l.to_ascii_lowercase();
        if let Some(v) = lower.strip_prefix("content-length:") {
            len = v.trim().parse().ok();
        }
        if lower.starts_with("transfer-encoding:") && lower.contains("chunked") {
            chunked = true;
        }
    }
    let mut body = Vec::new();
    if chunked {
        loop {
            line.clear();
            r.read_line(&mut line).unwrap();
            let n = usize::from_str_radix(line.trim(), 16).unwrap_or(0);
            if n == 0 {
                break;
            }
            let mut part = vec![0; n];
            r.read_exact(&mut part).unwrap();
            body.extend(part);
            line.clear();
            r.read_line(&mut line).unwrap();
        }
    } else if let Some(n) = len {
        body.resize(n, 0);
        r.read_exact(&mut body).unwrap();
    } else {
        r.read_to_end(&mut body).unwrap();
    }
    (status, body)
}

/// GETs `path` from a server on loopback `port`: (status, body).
pub fn http_get(port: u16, path: &str) -> (u16, Vec<u8>) {
    let mut s = TcpStream::connect(("127.0.0.1", port)).unwrap();
    write!(
        s,
        "GET {path} HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n"
    )
    .unwrap();
    read_response(s)
}

fn base64_decode(s: &str) -> Vec<u8> {
    let val = |c: u8| match c {
        b'A'..=b'Z' => c - b'A',
        b'a'..=b'z' => c - b'a' + 26,
        b'0'..=b'9' => c - b'0' + 52,
        b'+' => 62,
        b'/' => 63,
        _ => 0,
    };
    let bytes: Vec<u8> = s.bytes().filter(|c| !c.is_ascii_whitespace()).collect();
    let mut out = Vec::with_capacity(bytes.len() * 3 / 4);
    for quad in bytes.chunks(4) {
        let pad = quad.iter().filter(|&&c| c == b'=').count();
        let n = quad.iter().fold(0u32, |acc, &c| {
            (acc << 6) | u32::from(if c == b'=' { 0 } else { val(c) })
        });
        let n = n << (6 * (4 - quad.len() as u32));
        let b = [(n >> 16) as u8, (n >> 8) as u8, n as u8];
        out.extend_from_slice(&b[..3 - pad.min(2)]);
    }
    out
}

#[test]
fn base64_decodes_with_and_without_padding() {
    assert_eq!(base64_decode("aG9tZXNlZWs="), b"homeseek");
    assert_eq!(base64_decode("aG9tZQ=="), b"home");
    assert_eq!(base64_decode("aG9t"), b"hom");
}
