//! The browser client's speed in headless Chromium (Debian's, through
//! chromedriver) against `homeseek view` on loopback, on a 12-room home:
//! the wasm's size, cold load to the first interactive frame, the time of
//! an ObjectNav tick (one action, its 640×480 frame rendered by the CPU
//! rasterizer in wasm, drawn to the canvas), key press to new frame, and a
//! Pick-and-Place tick (with its physics tick). Prints JSON.
//!
//! `cargo build --release -p homeseek-client --target wasm32-unknown-unknown`
//! first; then `cargo bench -p homeseek-pipeline --bench browser`.

#[path = "../tests/common/webdriver.rs"]
#[allow(dead_code)]
mod webdriver;

use std::io::{BufRead, Write};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Duration;

use serde_json::{Value, json};

fn main() {
    let exe = Path::new(env!("CARGO_BIN_EXE_homeseek"));
    let wasm = exe
        .parent()
        .and_then(Path::parent)
        .unwrap()
        .join("wasm32-unknown-unknown/release/homeseek_client.wasm");
    let Some((chromium, driver)) = webdriver::find() else {
        eprintln!("browser bench: no chromium/chromedriver; skipped");
        return;
    };
    let bytes = std::fs::read(&wasm).expect("the client's wasm (see the bench's doc)");
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::best());
    gz.write_all(&bytes).unwrap();
    let gz = gz.finish().unwrap();
    let dir = std::env::temp_dir().join(format!("homeseek-browser-bench-{}", std::process::id()));
    let out = Command::new(exe)
        .args(["scene", "gen", "--seed", "7", "--rooms", "12", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(out.status.success());
    let mut server = Command::new(exe)
        .arg("view")
        .arg(dir.join("home_000007.glb"))
        .args(["--listen", "127.0.0.1:0", "--count", "2", "--wasm"])
        .arg(&wasm)
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut lines = std::io::BufReader::new(server.stdout.take().unwrap()).lines();
    let port: u16 = loop {
        let l = lines.next().unwrap().unwrap();
        if let Some(r) = l.strip_prefix("open http://127.0.0.1:") {
            break r.trim_end_matches('/').parse().unwrap();
        }
    };
    let url = format!("http://127.0.0.1:{port}/?task=objectnav&episode=0");
    let ready = "return window.homeseek && window.homeseek.state === 'ready'";
    // Cold loads: a fresh browser profile each time, nothing cached.
    let mut cold = Vec::new();
    for _ in 0..3 {
        let b = webdriver::Browser::launch(&chromium, &driver, 1000, 760);
        b.goto(&url);
        b.wait_for("ready", ready, Duration::from_secs(60));
        cold.push(
            b.eval("return window.homeseek.timings.sinceNavigation", json!([]))
                .as_f64()
                .unwrap(),
        );
    }
    // Ticks and key-to-frame latency: 60 taps, each after a quiet spell
    // (so it acts at once, as a participant's first press does).
    let b = webdriver::Browser::launch(&chromium, &driver, 1000, 760);
    b.goto(&url);
    b.wait_for("ready", ready, Duration::from_secs(60));
    b.eval("document.getElementById('help').hidden = true", json!([]));
    for k in 0..60u64 {
        b.tap(if k % 12 < 6 { "a" } else { "d" });
        b.wait_for(
            "the action",
            &format!("return (window.homeseek.actions ?? 0) >= {}", k + 1),
            Duration::from_secs(10),
        );
        std::thread::sleep(Duration::from_millis(160));
    }
    let t = b.eval("return window.homeseek.timings", json!([]));
    // Pick-and-Place: a physics tick and instance ids for the outline too.
    b.goto(&format!(
        "http://127.0.0.1:{port}/?task=pickplace&episode=0"
    ));
    b.wait_for("ready", ready, Duration::from_secs(60));
    b.eval("document.getElementById('help').hidden = true", json!([]));
    for k in 0..40u64 {
        b.tap(if k % 12 < 6 { "a" } else { "d" });
        b.wait_for(
            "the action",
            &format!("return (window.homeseek.actions ?? 0) >= {}", k + 1),
            Duration::from_secs(10),
        );
        std::thread::sleep(Duration::from_millis(60));
    }
    let pp = b.eval("return window.homeseek.timings", json!([]));
    let stats = |v: &Value| {
        let mut x: Vec<f64> = v
            .as_array()
            .unwrap()
            .iter()
            .filter_map(Value::as_f64)
            .collect();
        x.sort_by(f64::total_cmp);
        json!({ "n": x.len(), "median_ms": x[x.len() / 2], "p95_ms": x[(x.len() * 95 / 100).min(x.len() - 1)] })
    };
    let version = Command::new(&chromium)
        .arg("--version")
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_default();
    println!(
        "{}",
        serde_json::to_string_pretty(&json!({
            "browser": version,
            "scene": "home_000007 (12 rooms)",
            "wasm_bytes": bytes.len(),
            "wasm_gzip_bytes": gz.len(),
            "cold_load_to_first_frame_ms": cold,
            "wasm_step_and_640x480_frame_ms": stats(&t["wasm"]),
            "tick_with_canvas_draw_ms": stats(&t["ticks"]),
            "pickplace_wasm_step_physics_and_frame_ms": stats(&pp["wasm"]),
            "key_to_frame_ms": stats(&t["keyToFrame"]),
        }))
        .unwrap()
    );
    drop(b);
    let _ = server.kill();
    let _ = server.wait();
    let _ = std::fs::remove_dir_all(&dir);
}
