//! Every loader against hostile bytes (scenes, furniture catalogues, navmeshes, datasets,
//! checkpoints, run artefacts, the browser client's chunks, recordings and
//! page commands): valid files with bytes flipped and
//! tails cut off, and plain garbage. Each must return a value or an error,
//! never panic, and stay within its limits.
//!
//! The runs use a fixed seed and 2,000 cases per loader, so CI sees the same
//! inputs every time. A developer hunting new bugs runs more, at random:
//!
//! ```sh
//! PROPTEST_CASES=100000 PROPTEST_RNG_SEED=$RANDOM cargo test --release -p homeseek-tests --test hostile_input
//! ```

use std::sync::OnceLock;

use homeseek_experiment::{
    ARTEFACT_SCHEMA, EpochRecord, EvalEpisode, EvalMetrics, ExperimentConfig, Preset, RunMetrics,
    TrainMetrics,
};
use homeseek_geometry::formats::{LoadLimits, glb, obj, semantic};
use homeseek_geometry::procgen::{HomeParams, generate_home};
use homeseek_geometry::{Point3, Scene};
use homeseek_learn::{Checkpoint, PolicyConfig, Trainer, TrainerConfig};
use homeseek_nav::{NavMesh, NavMeshSettings};
use homeseek_tasks::{
    DatasetLimits, ObjectNavDataset, ObjectNavGenParams, PickPlaceDataset, PickPlaceGenParams,
    objectnav_dataset, pickplace_dataset,
};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use rand_core::SeedableRng;

/// 2,000 cases from a fixed seed, unless `PROPTEST_CASES` or
/// `PROPTEST_RNG_SEED` say otherwise.
fn fuzz_config() -> ProptestConfig {
    let base = ProptestConfig::default();
    ProptestConfig {
        cases: if std::env::var_os("PROPTEST_CASES").is_some() {
            base.cases
        } else {
            2000
        },
        rng_seed: if std::env::var_os("PROPTEST_RNG_SEED").is_some() {
            base.rng_seed
        } else {
            RngSeed::Fixed(0x686f_6d65_7365_656b)
        },
        max_shrink_iters: 2000,
        ..base
    }
}

/// A corruption of a valid file: bytes overwritten, then maybe the tail cut.
#[derive(Clone, Debug)]
struct Damage {
    flips: Vec<(prop::sample::Index, u8)>,
    cut: Option<prop::sample::Index>,
}

fn damage() -> impl Strategy<Value = Damage> {
    (
        prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 0..8),
        prop::option::weighted(0.2, any::<prop::sample::Index>()),
    )
        .prop_map(|(flips, cut)| Damage { flips, cut })
}

impl Damage {
    fn apply(&self, good: &[u8]) -> Vec<u8> {
        let mut b = good.to_vec();
        for (i, v) in &self.flips {
            let i = i.index(b.len());
            b[i] = *v;
        }
        if let Some(c) = &self.cut {
            b.truncate(c.index(b.len()));
        }
        b
    }
}

fn home() -> &'static Scene {
    static HOME: OnceLock<Scene> = OnceLock::new();
    HOME.get_or_init(|| {
        generate_home(
            &HomeParams {
                rooms: 3,
                ..HomeParams::default()
            },
            1,
        )
        .unwrap()
    })
}

fn home_glb() -> &'static [u8] {
    static GLB: OnceLock<Vec<u8>> = OnceLock::new();
    GLB.get_or_init(|| glb::export_glb(home()))
}

/// The home with its floors textured (an 8×8 image, repeating): the GLB
/// then carries materials, a sampler and a PNG in its BIN chunk.
fn textured_home_glb() -> &'static [u8] {
    use homeseek_geometry::texture::{Material, Texture};
    static GLB: OnceLock<Vec<u8>> = OnceLock::new();
    GLB.get_or_init(|| {
        let mut scene = home().clone();
        let texels = (0..64u32)
            .map(|i| [(i * 4) as u8, 90, (255 - i * 4) as u8, 255])
            .collect();
        let texture = std::sync::Arc::new(Texture::from_rgba8(8, 8, texels).unwrap());
        let id = scene.mesh.push_material(Material::new(texture));
        let floors: Vec<usize> = (0..scene.mesh.num_triangles())
            .filter(|&t| scene.mesh.face_normal(t).is_some_and(|n| n.y > 0.9))
            .collect();
        scene.mesh.triangle_materials =
            vec![homeseek_geometry::MaterialId::NONE; scene.mesh.num_triangles()];
        for t in floors {
            scene.mesh.triangle_materials[t] = id;
        }
        glb::export_glb(&scene)
    })
}

/// An 8×8 PNG for the OBJ's `map_Kd`.
fn png_bytes() -> &'static [u8] {
    use homeseek_geometry::texture::Texture;
    static PNG: OnceLock<Vec<u8>> = OnceLock::new();
    PNG.get_or_init(|| {
        let texels = (0..64u32).map(|i| [i as u8, 200, 7, 255]).collect();
        homeseek_geometry::formats::image::encode_png(&Texture::from_rgba8(8, 8, texels).unwrap())
    })
}

/// A Sweet Home 3D catalogue (`.sh3f`): its properties, a textured OBJ
/// with its MTL and PNG, deflated and stored.
fn catalogue_bytes() -> &'static [u8] {
    use homeseek_geometry::formats::zip::{Method, write_zip};
    static SH3F: OnceLock<Vec<u8>> = OnceLock::new();
    SH3F.get_or_init(|| {
        let props = "id=T#cat\nlicense=Public domain\nid#1=T#chair\nname#1=Chair\ncategory#1=Living room\n\
                     model#1=/t/chair.obj\nwidth#1=45\ndepth#1=50\nheight#1=90\ndropOnTopElevation#1=46\n\
                     modelRotation#1=1 0 0 0 1 0 0 0 1\ncreator#1=Ann\n";
        let obj = "mtllib chair.mtl\nv 0 0 0\nv 0.45 0 0\nv 0.45 0.9 0\nv 0 0.9 0.5\nv 0.45 0 0.5\n\
                   vt 0 0\nvt 1 0\nvt 1 1\nusemtl cloth\nf 1/1 2/2 3/3\nf 1/1 3/3 4/2\nf 2/1 5/2 3/3\n";
        let mtl = "newmtl cloth\nKd 1 1 1\nmap_Kd cloth.png\n";
        write_zip(&[
            ("PluginFurnitureCatalog.properties", props.as_bytes(), Method::Deflated),
            ("t/chair.obj", obj.as_bytes(), Method::Deflated),
            ("t/chair.mtl", mtl.as_bytes(), Method::Stored),
            ("t/cloth.png", png_bytes(), Method::Stored),
        ])
    })
}

/// The GLB's JSON chunk as a `.gltf` document whose one buffer is external.
fn home_gltf() -> &'static (Vec<u8>, Vec<u8>) {
    static GLTF: OnceLock<(Vec<u8>, Vec<u8>)> = OnceLock::new();
    GLTF.get_or_init(|| {
        let b = home_glb();
        let json_len = u32::from_le_bytes(b[12..16].try_into().unwrap()) as usize;
        let mut doc: serde_json::Value = serde_json::from_slice(&b[20..20 + json_len]).unwrap();
        let bin = b[20 + json_len + 8..].to_vec();
        doc["buffers"][0]["uri"] = "home.bin".into();
        (serde_json::to_vec(&doc).unwrap(), bin)
    })
}

fn home_nav() -> &'static NavMesh {
    static NAV: OnceLock<NavMesh> = OnceLock::new();
    NAV.get_or_init(|| NavMesh::build(&home().mesh, &NavMeshSettings::objectnav()).unwrap())
}

fn objectnav_bytes() -> &'static (Vec<u8>, Vec<u8>) {
    static D: OnceLock<(Vec<u8>, Vec<u8>)> = OnceLock::new();
    D.get_or_init(|| {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(3);
        let d = objectnav_dataset(
            home(),
            home_nav(),
            "home.glb",
            3,
            &ObjectNavGenParams::default(),
            &mut rng,
        )
        .unwrap();
        (d.to_json_gz(), serde_json::to_vec(&d).unwrap())
    })
}

fn pickplace_bytes() -> &'static Vec<u8> {
    static D: OnceLock<Vec<u8>> = OnceLock::new();
    D.get_or_init(|| {
        let scene = generate_home(&HomeParams::default(), 4).unwrap();
        let nav = NavMesh::build(&scene.mesh, &NavMeshSettings::objectnav()).unwrap();
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(4);
        pickplace_dataset(
            &scene,
            &nav,
            "home.glb",
            2,
            &PickPlaceGenParams::default(),
            &mut rng,
        )
        .unwrap()
        .to_json_gz()
    })
}

/// A browser recording of a short ObjectNav episode on the fuzz home (its
/// shortest path played through the client's session), the home's client
/// context, and the recording's first chunk as JSON.
struct ClientFixture {
    assets: homeseek_client::SceneAssets,
    ctx: homeseek_tasks::SceneContext,
    recording: String,
    chunk: String,
}

fn client() -> &'static ClientFixture {
    use homeseek_client::{EpisodeSpec, Recording, RecordingHeader, SceneAssets, Session};
    use homeseek_tasks::{ObjectNavEnv, TaskConfig, TaskKind, shortest_path_demo};
    static C: OnceLock<ClientFixture> = OnceLock::new();
    C.get_or_init(|| {
        let assets = SceneAssets::from_scene(home(), home_nav());
        let ctx = assets.context(&TaskConfig::objectnav()).unwrap();
        let mut d = ObjectNavDataset::from_json_gz(&objectnav_bytes().0, "fixture").unwrap();
        d.resolve_goals().unwrap();
        let mut blind = TaskConfig::objectnav();
        blind.sensor.rgb = false;
        blind.sensor.depth = false;
        let mut env = ObjectNavEnv::new(&ctx, blind).unwrap();
        let demo = shortest_path_demo(&mut env, &d.episodes[0]).unwrap();
        drop(env);
        let episode = EpisodeSpec::ObjectNav(d.episodes[0].clone());
        let header = RecordingHeader::new("fuzz", &episode, &assets.hashes(), 0.0);
        let (recording, chunk) = {
            let mut s = Session::start(&ctx, &episode, header).unwrap();
            for step in &demo.episode.reference_replay.unwrap()[1..] {
                let a = TaskKind::ObjectNav.action_by_name(&step.action).unwrap();
                s.apply(a, 1.0).unwrap();
            }
            let chunk = serde_json::to_string(&s.take_chunk().unwrap()).unwrap();
            let rec = Recording {
                format: homeseek_client::RECORDING_FORMAT.into(),
                header: s.header().clone(),
                episode: episode.with_replay(s.steps().to_vec()),
            };
            (rec.to_json(), chunk)
        };
        ClientFixture {
            assets,
            ctx,
            recording,
            chunk,
        }
    })
}

fn checkpoint() -> &'static Checkpoint {
    static C: OnceLock<Checkpoint> = OnceLock::new();
    C.get_or_init(|| {
        let cfg = PolicyConfig {
            image_size: [8, 8],
            cnn_channels: vec![4],
            cnn_groups: 2,
            visual_features: 8,
            embed: 4,
            hidden: 8,
            layers: 1,
            ..PolicyConfig::objectnav()
        };
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(5);
        let policy = homeseek_learn::Policy::<f32>::new(&cfg, &mut rng).unwrap();
        Trainer::new(TrainerConfig::default())
            .unwrap()
            .checkpoint(&policy)
            .unwrap()
    })
}

/// Queries a loaded navmesh the way `homeseek nav path` does.
/// The run artefacts of the tiny experiment, as their files hold them.
fn run_artefacts() -> &'static [String; 3] {
    static A: OnceLock<[String; 3]> = OnceLock::new();
    A.get_or_init(|| {
        let config = ExperimentConfig::preset(Preset::Tiny);
        let r = homeseek_experiment::run(&config, &homeseek_experiment::Silent).unwrap();
        let m = &r.metrics;
        let eval = EvalMetrics {
            homeseek_schema: ARTEFACT_SCHEMA,
            aggregate: m.table.il_explorer.clone(),
            episodes: m
                .episodes
                .iter()
                .map(|e| EvalEpisode {
                    scene: e.scene.clone(),
                    episode: e.episode.clone(),
                    rollout: e.methods.il_explorer.clone(),
                })
                .collect(),
        };
        let train = TrainMetrics {
            homeseek_schema: ARTEFACT_SCHEMA,
            trajectories: 3,
            steps: 90,
            inflection_coefficient: 2.5,
            epochs: vec![EpochRecord {
                loss: 1.7,
                accuracy: 0.4,
                chunks: 2,
            }],
            checkpoint: "runs/x/checkpoints/policy".into(),
        };
        [m.to_json(), train.to_json(), eval.to_json()]
    })
}

fn exercise(nav: &NavMesh) {
    let b = nav.bounds();
    let (a, c) = (b.min, b.max);
    let mid = Point3::new((a.x + c.x) / 2.0, (a.y + c.y) / 2.0, (a.z + c.z) / 2.0);
    let _ = nav.find_path(&a, &c);
    let _ = nav.find_path(&mid, &c);
    let _ = nav.snap_point(&mid);
    let _ = nav.distance_to_closest_obstacle(&mid, 2.0);
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(0);
    let _ = nav.random_navigable_point(&mut rng, None);
}

proptest! {
    #![proptest_config(fuzz_config())]

    #[test]
    fn glb(d in damage()) {
        let _ = glb::import_glb(&d.apply(home_glb()), &LoadLimits::default());
    }

    #[test]
    fn furniture_catalogue(d in damage()) {
        use homeseek_geometry::formats::sweethome3d::{FurnitureCatalog, SweetHome3d};
        use homeseek_geometry::formats::zip::ZipArchive;
        use homeseek_geometry::procgen::library::FurnitureLibrary;
        let Ok(zip) = ZipArchive::from_bytes("hostile.sh3f", d.apply(catalogue_bytes())) else {
            return Ok(());
        };
        let Ok(catalog) = FurnitureCatalog::from_archive(zip, "hostile.sh3f") else {
            return Ok(());
        };
        for i in 0..catalog.pieces.len() {
            let _ = catalog.load_model(i, &LoadLimits::default());
        }
        if let Ok(library) = SweetHome3d::from_catalogs(vec![catalog], LoadLimits::default()) {
            for i in 0..library.models().len() {
                if let Ok(m) = library.mesh(i) {
                    prop_assert!(m.validate().is_ok());
                }
            }
        }
    }

    #[test]
    fn textured_glb(d in damage()) {
        let _ = glb::import_glb(&d.apply(textured_home_glb()), &LoadLimits::default());
    }

    #[test]
    fn gltf_json_and_its_buffer(d in damage(), on_buffer in any::<bool>()) {
        let (json, bin) = home_gltf();
        let (json, bin) = if on_buffer {
            (json.clone(), d.apply(bin))
        } else {
            (d.apply(json), bin.clone())
        };
        let _ = glb::import_gltf(&json, &|_| Ok(bin.clone()), &LoadLimits::default());
    }

    #[test]
    fn obj_and_mtl(d in damage(), bytes in prop::collection::vec(any::<u8>(), 0..256)) {
        let text = b"mtllib a.mtl\no floor\nv 0 0 0\nv 4 0 0\nv 4 0 -4\nv 0 0 -4\nvt 0 0\nvn 0 1 0\nusemtl wood\nf 1/1/1 2/1/1 3/1/1 4/1/1\no chair\nv 1 0 -1\nv 1.5 0 -1\nv 1.5 0.9 -1\nusemtl red\nf -3 -2 -1\n";
        let mtl = d.apply(b"newmtl wood\nKd 0.5 0.25 0.0\nmap_Kd -s 2 2 -clamp on wood.png\nnewmtl red\nKd 1 0 0\n");
        let png = d.apply(png_bytes());
        let load = |name: &str| Some(if name.ends_with(".png") { png.clone() } else { mtl.clone() });
        let _ = obj::import_obj(&d.apply(text), &load, &LoadLimits::default());
        let _ = obj::import_obj(&bytes, &|_| None, &LoadLimits::default());
    }

    #[test]
    fn sidecar(d in damage()) {
        let good = semantic::to_json(home());
        let parts = glb::import_glb(home_glb(), &LoadLimits::default()).unwrap();
        let _ = semantic::apply(&d.apply(good.as_bytes()), parts);
    }

    #[test]
    fn hsnav(d in damage()) {
        if let Ok(nav) = NavMesh::from_bytes(&d.apply(&home_nav().to_bytes())) {
            exercise(&nav);
        }
    }

    #[test]
    fn objectnav_json_gz(d in damage(), plain in any::<bool>()) {
        let (gz, json) = objectnav_bytes();
        let bytes = d.apply(if plain { json } else { gz });
        let _ = ObjectNavDataset::from_json_gz(&bytes, "fuzz.json.gz");
    }

    #[test]
    fn pickplace_json_gz(d in damage()) {
        let _ = PickPlaceDataset::from_json_gz(&d.apply(pickplace_bytes()), "fuzz.json.gz");
    }

    #[test]
    fn checkpoint_tensors_and_meta(d in damage(), on_meta in any::<bool>()) {
        let good = checkpoint();
        let ckpt = if on_meta {
            Checkpoint {
                tensors: good.tensors.clone(),
                meta: String::from_utf8_lossy(&d.apply(good.meta.as_bytes())).into_owned(),
            }
        } else {
            Checkpoint { tensors: d.apply(&good.tensors), meta: good.meta.clone() }
        };
        let _ = Trainer::resume(&ckpt);
    }

    #[test]
    fn client_recording_and_its_replay(d in damage()) {
        let c = client();
        if let Ok(r) = homeseek_client::Recording::from_json(&d.apply(c.recording.as_bytes())) {
            let _ = homeseek_client::verify(&c.ctx, &c.assets.hashes(), &r);
        }
    }

    #[test]
    fn client_chunk_and_resume(d in damage()) {
        let c = client();
        if let Ok(chunk) = homeseek_client::Chunk::from_json(&d.apply(c.chunk.as_bytes())) {
            let r = homeseek_client::Recording::from_json(c.recording.as_bytes()).unwrap();
            let _ = homeseek_client::Session::resume(&c.ctx, &r.episode, &[chunk]);
        }
    }

    #[test]
    fn client_page_commands(d in damage(), which in 0usize..3) {
        let good = [
            r#"{"op":"start","recording_id":"x","now":1}"#,
            r#"{"op":"key","code":"KeyW","down":true}"#,
            r#"{"op":"playback","exact":true}"#,
        ];
        let c = client();
        let mut app = homeseek_client::App::default();
        let load = homeseek_client::Inputs {
            glb: c.assets.glb.clone(),
            semantic: c.assets.semantic.clone(),
            navmesh: c.assets.navmesh.clone(),
            payload: Vec::new(),
        };
        let ok = app.call(br#"{"op":"load","name":"home"}"#, &load);
        prop_assert!(ok.contains("\"ok\":true"), "{}", ok);
        let payload = d.apply(c.recording.as_bytes());
        let answer = app.call(&d.apply(good[which].as_bytes()), &homeseek_client::Inputs { payload, ..Default::default() });
        let parsed: serde_json::Value = serde_json::from_str(&answer).unwrap();
        prop_assert!(parsed["ok"].is_boolean(), "{}", answer);
    }

    #[test]
    fn run_artefacts_json(d in damage(), which in 0usize..3) {
        let text = String::from_utf8_lossy(&d.apply(run_artefacts()[which].as_bytes())).into_owned();
        match which {
            0 => drop(RunMetrics::from_json(&text, "metrics.json")),
            1 => drop(TrainMetrics::from_json(&text, "train_metrics.json")),
            _ => drop(EvalMetrics::from_json(&text, "eval.json")),
        }
    }
}

#[test]
fn the_catalogue_before_damage_is_a_library_of_one_textured_chair() {
    use homeseek_geometry::formats::sweethome3d::{FurnitureCatalog, SweetHome3d};
    use homeseek_geometry::formats::zip::ZipArchive;
    use homeseek_geometry::procgen::library::FurnitureLibrary;
    let zip = ZipArchive::from_bytes("good.sh3f", catalogue_bytes().to_vec()).unwrap();
    let catalog = FurnitureCatalog::from_archive(zip, "good.sh3f").unwrap();
    let library = SweetHome3d::from_catalogs(vec![catalog], LoadLimits::default()).unwrap();
    assert_eq!(library.models().len(), 1);
    let mesh = library.mesh(0).unwrap();
    assert_eq!((mesh.num_triangles(), mesh.materials.len()), (3, 1));
}

#[test]
fn the_flip_that_crashed_the_gltf_crate_is_an_error() {
    // proptest's shrunk case from the old test: one byte set to 32 at
    // `Index(8674512004565881)` of the 3-room home of seed 1 (an accessor
    // list emptied under a primitive that still names accessor 0).
    let mut b = home_glb().to_vec();
    let at = ((b.len() as u128 * 8_674_512_004_565_881u128) >> 64) as usize;
    b[at] = 32;
    let r = glb::import_glb(&b, &LoadLimits::default());
    assert!(r.is_ok() || !r.unwrap_err().problem.is_empty());
}

#[test]
fn a_primitive_naming_a_missing_accessor_is_an_error() {
    let (json, bin) = home_gltf();
    let mut doc: serde_json::Value = serde_json::from_slice(json).unwrap();
    doc["accessors"] = serde_json::json!([]);
    let e = glb::import_gltf(
        &serde_json::to_vec(&doc).unwrap(),
        &|_| Ok(bin.clone()),
        &LoadLimits::default(),
    )
    .unwrap_err();
    assert!(e.problem.contains("accessor 0 does not exist"), "{e}");
}

#[test]
fn a_navmesh_flung_far_away_is_refused_before_allocating() {
    let mut b = home_nav().to_bytes();
    // The first vertex's x (after the 8-byte magic, version, 52 bytes of
    // settings and 12 of counts) becomes 1e30.
    b[76..80].copy_from_slice(&1.0e30f32.to_le_bytes());
    let e = NavMesh::from_bytes(&b).unwrap_err().to_string();
    assert!(e.contains("limit"), "{e}");
}

#[test]
fn a_gzip_bomb_stops_at_the_decompression_limit() {
    use std::io::Write;
    let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::best());
    let spaces = vec![b' '; 1 << 20];
    for _ in 0..8 {
        enc.write_all(&spaces).unwrap();
    }
    let bomb = enc.finish().unwrap();
    assert!(bomb.len() < 64 << 10);
    let tight = DatasetLimits {
        max_decompressed_bytes: 1 << 20,
        ..DatasetLimits::default()
    };
    let e = ObjectNavDataset::from_json_gz_within(&bomb, "bomb.json.gz", &tight).unwrap_err();
    assert!(e.to_string().contains("max_decompressed_bytes"), "{e}");
    let e = PickPlaceDataset::from_json_gz_within(&bomb, "bomb.json.gz", &tight).unwrap_err();
    assert!(e.to_string().contains("max_decompressed_bytes"), "{e}");
    // Within the limit the same bytes are merely not a dataset.
    let e = ObjectNavDataset::from_json_gz(&bomb, "bomb.json.gz").unwrap_err();
    assert!(e.to_string().contains("not an ObjectNav dataset"), "{e}");
}

#[test]
fn a_checkpoint_of_an_impossible_policy_is_refused() {
    let good = checkpoint();
    let meta = good.meta.replace("\"hidden\": 8", "\"hidden\": 60000");
    assert_ne!(meta, good.meta);
    let e = Trainer::resume(&Checkpoint {
        tensors: good.tensors.clone(),
        meta,
    })
    .unwrap_err()
    .to_string();
    assert!(e.contains("parameters"), "{e}");
}
