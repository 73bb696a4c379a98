//! Habitat's `.navmesh` (Detour tiles): files written here from Detour's
//! published layout, from navmeshes homeseek built, read back and searched.

use homeseek_geometry::Point3;
use homeseek_geometry::procgen::{HomeParams, generate_home};
use homeseek_nav::{NavError, NavMesh, NavMeshSettings};
use proptest::prelude::*;
use rand_core::SeedableRng;

const EXT_LINK: u16 = 0x8000;

fn u32s(out: &mut Vec<u8>, v: &[u32]) {
    for x in v {
        out.extend_from_slice(&x.to_le_bytes());
    }
}

fn f32s(out: &mut Vec<u8>, v: &[f32]) {
    for x in v {
        out.extend_from_slice(&x.to_le_bytes());
    }
}

fn pad4(out: &mut Vec<u8>) {
    while !out.len().is_multiple_of(4) {
        out.push(0);
    }
}

/// One polygon of a tile: corner indices into the tile's vertices, Detour
/// neighbour codes (0 wall, `k + 1` polygon k, `EXT_LINK` a portal), flags,
/// and detail triangles as positions.
struct Poly {
    corners: Vec<u16>,
    neis: Vec<u16>,
    flags: u16,
    detail: Vec<[Point3; 3]>,
}

/// Detour tile data (dtMeshHeader version 7 and its sections, each padded
/// to 4 bytes); every detail triangle corner is written as a detail vertex.
fn tile_bytes(verts: &[Point3], polys: &[Poly], agent: [f32; 3], cell: f32) -> Vec<u8> {
    let tris: usize = polys.iter().map(|p| p.detail.len()).sum();
    let mut out = Vec::new();
    u32s(&mut out, &[u32::from_be_bytes(*b"DNAV"), 7, 0, 0, 0, 0]);
    u32s(
        &mut out,
        &[
            polys.len() as u32,
            verts.len() as u32,
            0,
            polys.len() as u32,
            (3 * tris) as u32,
            tris as u32,
            0,
            0,
            polys.len() as u32,
        ],
    );
    f32s(&mut out, &agent);
    f32s(
        &mut out,
        &[-100.0, -100.0, -100.0, 100.0, 100.0, 100.0, 1.0 / cell],
    );
    assert_eq!(out.len(), 100);
    for v in verts {
        f32s(&mut out, &[v.x, v.y, v.z]);
    }
    for p in polys {
        u32s(&mut out, &[0]);
        let mut c = [0u16; 6];
        let mut n = [0u16; 6];
        c[..p.corners.len()].copy_from_slice(&p.corners);
        n[..p.neis.len()].copy_from_slice(&p.neis);
        for x in c.iter().chain(&n).chain([&p.flags]) {
            out.extend_from_slice(&x.to_le_bytes());
        }
        out.push(p.corners.len() as u8);
        out.push(0); // area 0, ground polygon
    }
    pad4(&mut out);
    let (mut vbase, mut tbase) = (0u32, 0u32);
    for p in polys {
        u32s(&mut out, &[vbase, tbase]);
        out.extend_from_slice(&[(3 * p.detail.len()) as u8, p.detail.len() as u8, 0, 0]);
        vbase += 3 * p.detail.len() as u32;
        tbase += p.detail.len() as u32;
    }
    for p in polys {
        for t in &p.detail {
            for q in t {
                f32s(&mut out, &[q.x, q.y, q.z]);
            }
        }
    }
    for p in polys {
        let n = p.corners.len() as u8;
        assert!(usize::from(n) + 3 * p.detail.len() < 256);
        for j in 0..p.detail.len() as u8 {
            out.extend_from_slice(&[n + 3 * j, n + 3 * j + 1, n + 3 * j + 2, 0]);
        }
    }
    pad4(&mut out);
    out
}

/// A navmesh set (`MSET`, version 1) of tiles.
fn set_bytes(tiles: &[Vec<u8>]) -> Vec<u8> {
    let mut out = Vec::new();
    u32s(
        &mut out,
        &[u32::from_be_bytes(*b"MSET"), 1, tiles.len() as u32],
    );
    f32s(&mut out, &[0.0, 0.0, 0.0, 100.0, 100.0]);
    u32s(&mut out, &[tiles.len() as u32, 4096]);
    for (k, t) in tiles.iter().enumerate() {
        u32s(&mut out, &[k as u32 + 1, t.len() as u32]);
        out.extend_from_slice(t);
    }
    out
}

/// A homeseek navmesh written as Detour tiles: one tile, or two split at
/// x = `split` with portals between them and each tile its own vertices.
fn as_detour(nav: &NavMesh, split: Option<f32>) -> Vec<u8> {
    let polys = nav.polygons();
    let tile_of = |p: usize| {
        let c = polys[p].aabb.center();
        usize::from(split.is_some_and(|x| c.x > x))
    };
    let count = if split.is_some() { 2 } else { 1 };
    let s = nav.settings();
    let mut tiles = Vec::new();
    for t in 0..count {
        let mine: Vec<usize> = (0..polys.len()).filter(|&p| tile_of(p) == t).collect();
        let local: std::collections::BTreeMap<usize, u16> = mine
            .iter()
            .enumerate()
            .map(|(k, &p)| (p, k as u16))
            .collect();
        let mut verts: Vec<Point3> = Vec::new();
        let mut vmap = std::collections::BTreeMap::new();
        let mut out = Vec::new();
        for &p in &mine {
            let poly = &polys[p];
            let corners = poly
                .vertices
                .iter()
                .map(|&v| {
                    *vmap.entry(v).or_insert_with(|| {
                        verts.push(nav.vertices()[v as usize]);
                        verts.len() as u16 - 1
                    })
                })
                .collect();
            let neis = poly
                .neighbours
                .iter()
                .map(|n| match n {
                    None => 0,
                    Some(q) if tile_of(*q as usize) == t => local[&(*q as usize)] + 1,
                    Some(_) => EXT_LINK,
                })
                .collect();
            let d = poly.detail.clone();
            out.push(Poly {
                corners,
                neis,
                flags: 1,
                detail: nav.detail_triangles()[d.start as usize..d.end as usize].to_vec(),
            });
        }
        tiles.push(tile_bytes(
            &verts,
            &out,
            [s.agent_height, s.agent_radius, s.agent_max_climb],
            s.cell_size,
        ));
    }
    set_bytes(&tiles)
}

fn home_nav(seed: u64) -> (NavMesh, homeseek_geometry::Scene) {
    let scene = generate_home(
        &HomeParams {
            rooms: 5,
            ..HomeParams::default()
        },
        seed,
    )
    .unwrap();
    (
        NavMesh::build(&scene.mesh, &NavMeshSettings::objectnav()).unwrap(),
        scene,
    )
}

#[test]
fn a_navmesh_written_as_detour_tiles_gives_the_same_geodesics() {
    let (nav, scene) = home_nav(4);
    let split = scene.mesh.aabb().center().x;
    for tiles in [None, Some(split)] {
        // One tile through homeseek's own writer, two through this file's.
        let bytes = match tiles {
            None => nav.to_detour().unwrap(),
            Some(_) => as_detour(&nav, tiles),
        };
        let back = NavMesh::from_detour(&bytes).unwrap();
        assert_eq!(back.polygons().len(), nav.polygons().len());
        assert_eq!(back.islands().len(), nav.islands().len(), "tiles {tiles:?}");
        assert!((back.navigable_area() - nav.navigable_area()).abs() < 1e-3);
        let s = back.settings();
        assert_eq!((s.agent_radius, s.agent_height), (0.18, 0.88));
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(5);
        let mut compared = 0;
        for _ in 0..60 {
            let a = nav.random_navigable_point(&mut rng, Some(0)).unwrap().point;
            let b = nav.random_navigable_point(&mut rng, Some(0)).unwrap().point;
            let want = nav.find_path(&a, &b).unwrap().map(|p| p.length);
            let got = back.find_path(&a, &b).unwrap().map(|p| p.length);
            match (want, got) {
                (Some(w), Some(g)) => {
                    assert!(
                        (w - g).abs() <= 1e-4 * w.max(1.0),
                        "{w} vs {g} (tiles {tiles:?})"
                    );
                    compared += 1;
                }
                (w, g) => assert_eq!(w.is_some(), g.is_some()),
            }
        }
        assert!(compared > 40);
    }
}

#[test]
fn disabled_and_degenerate_polygons_are_dropped_and_their_neighbours_walled() {
    // Three unit squares in a row; the middle one is disabled, so the
    // outer two are separate islands. A fourth, degenerate, is dropped.
    let v: Vec<Point3> = (0..4)
        .flat_map(|i| {
            [
                Point3::new(i as f32, 0.0, 0.0),
                Point3::new(i as f32, 0.0, -1.0),
            ]
        })
        .chain([Point3::new(9.0, 0.0, 0.0)])
        .collect();
    // Corner order (0,0),(0,-1),(1,-1),(1,0) for square i: 2i, 2i+1, 2i+3, 2i+2.
    let square = |i: u16, left: u16, right: u16, flags: u16| {
        let c = vec![2 * i, 2 * i + 1, 2 * i + 3, 2 * i + 2];
        let p = |k: u16| v[usize::from(k)];
        Poly {
            neis: vec![left, 0, right, 0],
            detail: vec![[p(c[0]), p(c[1]), p(c[2])], [p(c[0]), p(c[2]), p(c[3])]],
            corners: c,
            flags,
        }
    };
    let degenerate = Poly {
        corners: vec![8, 8, 8],
        neis: vec![0, 0, 0],
        flags: 1,
        detail: vec![[v[8], v[8], v[8]]],
    };
    let polys = vec![
        square(0, 0, 2, 1),
        square(1, 1, 3, 0x10),
        square(2, 2, 0, 1),
        degenerate,
    ];
    let nav = NavMesh::from_detour(&set_bytes(&[tile_bytes(
        &v,
        &polys,
        [0.88, 0.18, 0.2],
        0.05,
    )]))
    .unwrap();
    assert_eq!(nav.polygons().len(), 2);
    assert_eq!(nav.islands().len(), 2);
    assert!(
        nav.polygons()
            .iter()
            .all(|p| p.neighbours.iter().all(Option::is_none))
    );
    let a = Point3::new(0.5, 0.0, -0.5);
    let b = Point3::new(2.5, 0.0, -0.5);
    assert!(nav.find_path(&a, &b).unwrap().is_none());
}

#[test]
fn broken_detour_files_are_errors_that_say_why() {
    let (nav, _) = home_nav(2);
    let good = as_detour(&nav, None);
    let e = |b: &[u8]| match NavMesh::from_detour(b) {
        Err(NavError::Corrupt(m)) => m,
        other => panic!("expected an error, got {other:?}"),
    };
    assert!(e(b"HSNAVMSH").contains("MSET"));
    let mut v2 = good.clone();
    v2[4] = 2;
    assert!(e(&v2).contains("version 2"));
    assert!(e(&good[..good.len() - 10]).contains("truncated"));
    let mut many = good.clone();
    many[8..12].copy_from_slice(&1_000_000u32.to_le_bytes());
    assert!(e(&many).contains("cannot fit"));
    // A tile whose polygon count is absurd.
    let mut huge = good.clone();
    let at = 40 + 8 + 24; // the tile's polyCount
    huge[at..at + 4].copy_from_slice(&50_000_000u32.to_le_bytes());
    assert!(e(&huge).contains("need more than"), "{}", e(&huge));
    let mut dnav = good.clone();
    dnav[48] ^= 0xff;
    assert!(e(&dnav).contains("bad magic"));
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]
    #[test]
    fn damaged_detour_files_never_panic(
        cut in 0usize..6000, flips in prop::collection::vec((0usize..6000, any::<u8>()), 0..8),
    ) {
        use std::sync::OnceLock;
        static GOOD: OnceLock<Vec<u8>> = OnceLock::new();
        let good = GOOD.get_or_init(|| as_detour(&home_nav(1).0, Some(3.0)));
        let mut b = good.clone();
        for (at, x) in flips {
            let n = b.len();
            b[at % n] ^= x;
        }
        b.truncate(cut.max(8));
        let _ = NavMesh::from_detour(&b);
    }
}
