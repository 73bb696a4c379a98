//! What one chunk costs the store, alone (no HTTP, one writer): 20
//! recordings of a ~450-step ObjectNav episode (360 turns on the spot, then
//! the shortest path), each stored chunk by chunk, on SQLite and, when
//! `HOMESEEK_TEST_POSTGRES` names a server, PostgreSQL. Prints the time of a
//! chunk that leaves the recording incomplete and of the one that completes
//! it (the submission's commit), and the parse the server does before.
//!
//! `cargo run --release -p homeseek-collect --example store_speed`

#[path = "../tests/common/mod.rs"]
mod common;

use std::time::Instant;

#[tokio::main(flavor = "multi_thread")]
async fn main() {
    let h = common::home();
    let eps = common::objectnav_episodes(&h, 1);
    let (spec, actions) = &eps[0];
    let recordings: Vec<Vec<homeseek_client::Chunk>> = (0..20)
        .map(|r| common::play_looking(&h, spec, actions, &format!("r{r}"), 360))
        .collect();
    let dbs = common::databases("store-speed").await;
    for url in &dbs.urls {
        let backend = if url.starts_with("sqlite") {
            "SQLite"
        } else {
            "PostgreSQL"
        };
        let store = homeseek_collect::Store::open(url).await.unwrap();
        let (mut parse, mut middle, mut completing) = (0.0, 0.0, 0.0);
        let (mut n_middle, mut bytes) = (0usize, 0usize);
        for chunks in &recordings {
            for c in chunks {
                let text = serde_json::to_vec(c).unwrap();
                bytes += text.len();
                let t = Instant::now();
                let c = homeseek_client::Chunk::from_json(&text).unwrap();
                parse += t.elapsed().as_secs_f64();
                let t = Instant::now();
                store.put_chunk(spec, &c).await.unwrap();
                if c.last {
                    completing += t.elapsed().as_secs_f64();
                } else {
                    middle += t.elapsed().as_secs_f64();
                    n_middle += 1;
                }
            }
        }
        let n = n_middle + recordings.len();
        println!(
            "{backend}: {n} chunks of {:.0} bytes: parse {:.2} ms, store {:.2} ms, the completing one {:.2} ms",
            bytes as f64 / n as f64,
            parse / n as f64 * 1e3,
            middle / n_middle as f64 * 1e3,
            completing / recordings.len() as f64 * 1e3
        );
        store.close().await;
    }
}
