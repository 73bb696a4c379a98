//! Scratch: what one chunk costs the store.
#[path = "../tests/common/mod.rs"]
mod common;
use std::time::Instant;
#[tokio::main(flavor = "multi_thread")]
async fn main() {
    let h = common::home();
    let eps = common::objectnav_episodes(&h, 2);
    let (spec, actions) = &eps[0];
    for url in common::databases("cost").await {
        let store = homeseek_collect::Store::open(&url).await.unwrap();
        let mut n = 0;
        let mut bytes = 0;
        let t0 = Instant::now();
        let mut t_parse = 0.0;
        let (mut t_last, mut t_mid) = (0.0, 0.0);
        for r in 0..20 {
            let chunks = common::play_looking(&h, spec, actions, &format!("r{r}"), 360);
            for c in &chunks {
                let text = serde_json::to_vec(c).unwrap();
                bytes += text.len();
                let t = Instant::now();
                let c2 = homeseek_client::Chunk::from_json(&text).unwrap();
                t_parse += t.elapsed().as_secs_f64();
                let t = Instant::now();
                store.put_chunk(spec, &c2).await.unwrap();
                if c2.last {
                    t_last += t.elapsed().as_secs_f64();
                } else {
                    t_mid += t.elapsed().as_secs_f64();
                }
                n += 1;
            }
        }
        let dt = t0.elapsed().as_secs_f64();
        println!(
            "{url}: {n} chunks, {:.0} bytes each, parse {:.2} ms, total incl. play {:.2} ms each",
            bytes as f64 / n as f64,
            t_parse / n as f64 * 1e3,
            dt / n as f64 * 1e3
        );
        println!(
            "  put_chunk: middle {:.2} ms, completing {:.2} ms",
            t_mid / (n - 20) as f64 * 1e3,
            t_last / 20.0 * 1e3
        );
        let t = Instant::now();
        let mut m = 0;
        for r in 20..30 {
            let chunks = common::play_looking(&h, spec, actions, &format!("r{r}"), 360);
            m += chunks.len();
        }
        println!(
            "  play only: {:.2} ms per chunk",
            t.elapsed().as_secs_f64() / m as f64 * 1e3
        );
        store.close().await;
    }
}
