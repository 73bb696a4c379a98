//! What the store, study and validation tests share: a fresh database per
//! backend, and the 5-room home they play in.

#![allow(dead_code)] // not every test file uses every helper

use std::sync::atomic::{AtomicU32, Ordering};

use homeseek_client::SceneAssets;
use homeseek_geometry::procgen::{HomeParams, generate_home};
use homeseek_nav::NavMesh;
use homeseek_tasks::{SceneContext, TaskConfig};

pub static NEXT: AtomicU32 = AtomicU32::new(0);

/// A fresh database URL per backend.
pub async fn databases(tag: &str) -> Vec<String> {
    let n = NEXT.fetch_add(1, Ordering::Relaxed);
    let dir =
        std::env::temp_dir().join(format!("homeseek-collect-{}-{tag}-{n}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let mut urls = vec![format!("sqlite:{}", dir.join("collect.db").display())];
    match std::env::var("HOMESEEK_TEST_POSTGRES") {
        Ok(admin) => {
            sqlx::any::install_default_drivers();
            let mut c = <sqlx::AnyConnection as sqlx::Connection>::connect(&admin)
                .await
                .unwrap();
            let name = format!("homeseek_{}_{tag}_{n}", std::process::id());
            sqlx::query(sqlx::AssertSqlSafe(format!(
                "DROP DATABASE IF EXISTS {name}"
            )))
            .execute(&mut c)
            .await
            .unwrap();
            sqlx::query(sqlx::AssertSqlSafe(format!("CREATE DATABASE {name}")))
                .execute(&mut c)
                .await
                .unwrap();
            let base = admin.rsplit_once('/').map_or(admin.as_str(), |(b, _)| b);
            urls.push(format!("{base}/{name}"));
        }
        Err(_) if std::env::var("CI").as_deref() == Ok("true") => {
            panic!("CI must run these tests on PostgreSQL: set HOMESEEK_TEST_POSTGRES");
        }
        Err(_) => eprintln!(
            "\n!!! SKIPPED the PostgreSQL half of these tests: set HOMESEEK_TEST_POSTGRES=postgres://USER@HOST:PORT/DB\n"
        ),
    }
    urls
}

/// The 5-room home of seed 3, its served bytes and its context.
pub struct Home {
    pub assets: SceneAssets,
    pub ctx: SceneContext,
}

pub fn home() -> Home {
    let scene = generate_home(
        &HomeParams {
            rooms: 5,
            ..HomeParams::default()
        },
        3,
    )
    .unwrap();
    let nav = NavMesh::build(&scene.mesh, &TaskConfig::objectnav().navmesh).unwrap();
    let assets = SceneAssets::from_scene(&scene, &nav);
    let ctx = assets.context(&TaskConfig::objectnav()).unwrap();
    Home { assets, ctx }
}
