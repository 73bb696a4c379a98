//! Against Detour, on the peer scene of `shared/reference/peers.md` §1: a
//! 20 m × 20 m floor with walls, two doors and 8 boxes, built with Habitat's
//! default agent (radius 0.1 m, height 1.5 m). Detour's lengths for 1,000
//! random pairs (recast-navigation 0.43.1, identical to native Detour within
//! 1.5e-6 m) are in `tests/data/pairs_cs*.txt`: `sx sy sz ex ey ez length n`.
//!
//! Detour's geodesic is A*-then-funnel and is never shorter than the true
//! shortest path on its mesh. homeseek's path is exact on its own mesh (see
//! the oracle tests) and its mesh is Recast's (homeseek rasterises the
//! triangles itself, as C++ Recast does; rerecast 0.5's own rasteriser put
//! spans one cell past triangle edges lying on cell boundaries, which made
//! paths up to 15 cm longer than Detour's at some box corners). So on every
//! pair ours is no longer than Detour's, and much shorter wherever Detour's
//! corridor choice was poor.

use homeseek_geometry::Point3;
use homeseek_geometry::formats::{LoadLimits, load_scene};
use homeseek_nav::{NavMesh, NavMeshSettings};

struct Comparison {
    pairs: usize,
    shorter: usize,
    most_saved: f32,
    longer: usize,
    most_extra: f32,
}

fn compare(cell_size: f32, pairs: &str) -> Comparison {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    let scene = load_scene(&dir.join("scene.obj"), None, &LoadLimits::default()).unwrap();
    let settings = NavMeshSettings {
        cell_size,
        ..NavMeshSettings::default()
    };
    let nav = NavMesh::build(&scene.mesh, &settings).unwrap();
    let text = std::fs::read_to_string(dir.join(pairs)).unwrap();
    let mut c = Comparison {
        pairs: 0,
        shorter: 0,
        most_saved: 0.0,
        longer: 0,
        most_extra: 0.0,
    };
    for line in text.lines() {
        let v: Vec<f32> = line
            .split_whitespace()
            .map(|t| t.parse().unwrap())
            .collect();
        // Detour's surface lies one cell height above the floor; ours on it.
        let (a, b) = (Point3::new(v[0], 0.0, v[2]), Point3::new(v[3], 0.0, v[5]));
        let detour = v[6];
        let ours = nav
            .find_path(&a, &b)
            .unwrap()
            .unwrap_or_else(|| panic!("no path for {line}"));
        assert!(
            (ours.points[0].x - a.x).abs() < 1e-4 && (ours.points[0].z - a.z).abs() < 1e-4,
            "{line}"
        );
        if ours.length > detour + 1e-4 {
            c.longer += 1;
            c.most_extra = c.most_extra.max(ours.length - detour);
        } else if ours.length < detour - 1e-3 {
            c.shorter += 1;
            c.most_saved = c.most_saved.max(detour - ours.length);
        }
        c.pairs += 1;
    }
    println!(
        "cs {cell_size}: {} pairs; shorter than Detour on {} (by up to {:.3} m); longer on {} (by up to {:.3} m)",
        c.pairs, c.shorter, c.most_saved, c.longer, c.most_extra
    );
    c
}

#[test]
fn against_detour_at_cell_size_0_05() {
    let c = compare(0.05, "pairs_cs0.05.txt");
    assert_eq!(c.pairs, 1000);
    assert!(
        c.shorter >= 80 && c.most_saved > 2.0,
        "exact paths beat Detour's corridors"
    );
    assert_eq!(
        c.longer, 0,
        "never longer than Detour (by {} m)",
        c.most_extra
    );
}

#[test]
fn against_detour_at_cell_size_0_2() {
    let c = compare(0.2, "pairs_cs0.2.txt");
    assert_eq!(c.pairs, 1000);
    assert!(
        c.shorter >= 80 && c.most_saved > 4.0,
        "exact paths beat Detour's corridors"
    );
    assert_eq!(
        c.longer, 0,
        "never longer than Detour (by {} m)",
        c.most_extra
    );
}
