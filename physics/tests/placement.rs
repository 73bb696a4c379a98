//! The footprint program solved by Clarabel against an exact 2-D oracle.

use homeseek_physics::{SupportPolygon, fit_footprint};
use proptest::prelude::*;

/// The exact answer: the feasible region is the polygon's half-planes
/// tightened by the footprint's reach; its point nearest the target is the
/// target itself, a projection onto one constraint line, or a vertex where
/// two lines meet. Try them all.
fn oracle(
    support: &SupportPolygon,
    footprint: &[[f32; 2]],
    target: [f32; 2],
    margin: f32,
) -> Option<[f64; 2]> {
    let cons: Vec<([f64; 2], f64)> = support
        .half_planes()
        .into_iter()
        .map(|(n, d)| {
            let reach = footprint
                .iter()
                .map(|o| n[0] * o[0] as f64 + n[1] * o[1] as f64)
                .fold(f64::NEG_INFINITY, f64::max);
            (n, d - reach - margin as f64)
        })
        .collect();
    let feasible = |p: [f64; 2]| {
        cons.iter()
            .all(|(n, b)| n[0] * p[0] + n[1] * p[1] <= b + 1e-7)
    };
    let h = [target[0] as f64, target[1] as f64];
    let mut cands = vec![h];
    for (n, b) in &cons {
        let t = n[0] * h[0] + n[1] * h[1] - b;
        cands.push([h[0] - t * n[0], h[1] - t * n[1]]);
    }
    for i in 0..cons.len() {
        for j in i + 1..cons.len() {
            let (a, b1) = cons[i];
            let (c, b2) = cons[j];
            let det = a[0] * c[1] - a[1] * c[0];
            if det.abs() > 1e-12 {
                cands.push([(b1 * c[1] - a[1] * b2) / det, (a[0] * b2 - b1 * c[0]) / det]);
            }
        }
    }
    cands.into_iter().filter(|&p| feasible(p)).min_by(|p, q| {
        let d = |p: [f64; 2]| (p[0] - h[0]).powi(2) + (p[1] - h[1]).powi(2);
        d(*p).total_cmp(&d(*q))
    })
}

fn polygon() -> impl Strategy<Value = SupportPolygon> {
    // A convex polygon: points on an ellipse at sorted angles.
    (
        0.3f32..2.0,
        0.3f32..2.0,
        prop::collection::vec(0.0f32..std::f32::consts::TAU, 3..9),
        -3.0f32..3.0,
        -3.0f32..3.0,
    )
        .prop_filter_map("a proper polygon", |(rx, rz, mut angles, cx, cz)| {
            angles.sort_by(f32::total_cmp);
            let corners: Vec<[f32; 2]> = angles
                .iter()
                .map(|a| [cx + rx * a.cos(), cz + rz * a.sin()])
                .collect();
            let tris: Vec<[homeseek_geometry::math::Point3; 3]> = (1..corners.len() - 1)
                .map(|i| {
                    let p = |c: [f32; 2]| homeseek_geometry::math::Point3::new(c[0], 0.5, c[1]);
                    [p(corners[0]), p(corners[i]), p(corners[i + 1])]
                })
                .collect();
            SupportPolygon::from_triangles(&tris, 0.5)
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300,
        rng_seed: proptest::test_runner::RngSeed::Fixed(7), ..ProptestConfig::default() })]

    #[test]
    fn clarabel_finds_the_nearest_fitting_footprint(
        support in polygon(),
        hx in 0.01f32..0.4, hz in 0.01f32..0.4, yaw in 0.0f32..std::f32::consts::TAU,
        tx in -4.0f32..4.0, tz in -4.0f32..4.0,
    ) {
        let (s, c) = (yaw.sin(), yaw.cos());
        let footprint: Vec<[f32; 2]> = [(-hx, -hz), (hx, -hz), (hx, hz), (-hx, hz)]
            .iter()
            .map(|&(x, z)| [c * x + s * z, -s * x + c * z])
            .collect();
        let got = fit_footprint(&support, &footprint, [tx, tz], 0.01);
        let want = oracle(&support, &footprint, [tx, tz], 0.01);
        match (got, want) {
            (Some(g), Some(w)) => {
                let err = ((g[0] as f64 - w[0]).powi(2) + (g[1] as f64 - w[1]).powi(2)).sqrt();
                prop_assert!(err < 2e-3, "got {g:?}, exact {w:?}");
                // And the footprint really lies on the support.
                for o in &footprint {
                    prop_assert!(support.contains([g[0] + o[0], g[1] + o[1]]));
                }
            }
            (None, None) => {}
            // Near the fit/no-fit boundary the two may disagree by round-off.
            (None, Some(w)) => {
                let tighter = oracle(&support, &footprint, [tx, tz], 0.012);
                prop_assert!(tighter.is_none(), "missed a clear fit at {w:?}");
            }
            // A fit within the solver's 0.2 mm grid of the boundary is fine.
            (Some(g), None) => {
                let looser = oracle(&support, &footprint, [tx, tz], 0.0097);
                prop_assert!(looser.is_some(), "fit {g:?} where none exists");
            }
        }
    }
}
