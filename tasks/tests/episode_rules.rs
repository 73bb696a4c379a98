//! Generated ObjectNav episodes satisfy every rule, on any seed.

use homeseek_geometry::RayCaster;
use homeseek_geometry::math::Point3;
use homeseek_geometry::procgen::{HomeParams, generate_home};
use homeseek_tasks::*;
use proptest::prelude::*;
use rand_pcg::Pcg64Mcg;

fn check_rules(seed: u64, rooms: usize) -> Result<(), TestCaseError> {
    let scene = generate_home(
        &HomeParams {
            rooms,
            ..HomeParams::default()
        },
        seed,
    )
    .unwrap();
    let mut cfg = TaskConfig::objectnav();
    cfg.sensor.rgb = false;
    cfg.sensor.depth = false;
    let ctx = SceneContext::new(scene, &cfg).unwrap();
    let params = ObjectNavGenParams::default();
    let mut rng = Pcg64Mcg::new(seed as u128);
    let mut d =
        objectnav_dataset(&ctx.scene, &ctx.nav, "homeseek/h.glb", 5, &params, &mut rng).unwrap();
    prop_assert_eq!(d.episodes.len(), 5);
    let caster = RayCaster::new(&ctx.scene.mesh);
    // View points: navigable, within 1 m of the object's box on the floor
    // plane, and the object visible from the camera there.
    for goals in d.goals_by_category.values() {
        for g in goals {
            let object = ctx.scene.object(g.object_id).unwrap();
            prop_assert!(!g.view_points.is_empty());
            for v in g.view_points.iter().step_by(7) {
                let p = Point3::from(v.agent_state.position);
                prop_assert!(ctx.nav.is_navigable(&p, 0.05).unwrap());
                let flat = Point3::new(p.x, object.aabb.center().y, p.z);
                // The grid point is within 1 m; snapping moves it at most 1 cm.
                prop_assert!(object.aabb.distance_to_point(&flat) <= 1.0 + 0.011);
                let eye = Point3::new(p.x, p.y + 0.88, p.z);
                prop_assert!(v.iou > 0.0 && v.iou <= 1.0);
                // Visible: a ray from the eye to the object's centre or to
                // one of its triangles (pulled 1 cm inward) reaches the
                // object before anything else.
                let c = object.obb.center;
                let targets = std::iter::once(c).chain(object.triangles.clone().map(|t| {
                    let [a, b, q] = ctx.scene.mesh.triangle(t);
                    let m = Point3::from((a.coords + b.coords + q.coords) / 3.0);
                    let v = c - m;
                    if v.norm() > 0.01 {
                        m + v.normalize() * 0.01
                    } else {
                        m
                    }
                }));
                let visible = targets.into_iter().any(|m| {
                    let d = m - eye;
                    caster
                        .cast(&eye, &d, d.norm() + 0.05)
                        .unwrap()
                        .is_some_and(|h| h.instance_id == object.instance_id)
                });
                prop_assert!(
                    visible,
                    "object {} not visible from {:?}",
                    object.instance_id,
                    p
                );
            }
        }
    }
    d.resolve_goals().unwrap();
    for e in &d.episodes {
        let (start, rot) = e.start().unwrap();
        prop_assert!(ctx.nav.island_radius_at(&start).unwrap() >= 1.5);
        prop_assert!(
            rot.quaternion().i.abs() < 1e-6 && rot.quaternion().k.abs() < 1e-6,
            "yaw only"
        );
        let info = e.info.as_ref().unwrap();
        let geo = info.geodesic_distance.unwrap();
        prop_assert!((1.0..=30.0).contains(&geo));
        let mut nearest = f32::INFINITY;
        for g in &e.goals {
            let vps: Vec<Point3> = g
                .view_points
                .iter()
                .map(|v| Point3::from(v.agent_state.position))
                .collect();
            let dist = ctx
                .nav
                .geodesic_field(&vps)
                .unwrap()
                .distance(&start)
                .unwrap();
            prop_assert!(dist.is_finite(), "every instance reachable");
            nearest = nearest.min(dist);
        }
        prop_assert!(
            (nearest - geo).abs() < 1e-3,
            "info.geodesic_distance {} vs {}",
            geo,
            nearest
        );
        let closest = e
            .goals
            .iter()
            .find(|g| Some(g.object_id) == info.closest_goal_object_id)
            .unwrap();
        let euclid = (start - Point3::from(closest.position)).norm();
        prop_assert!((euclid - info.euclidean_distance.unwrap()).abs() < 1e-3);
    }
    Ok(())
}

proptest! {
    // A fixed seed keeps CI deterministic; the seeds it draws are homes.
    #![proptest_config(ProptestConfig { cases: 6, rng_seed: proptest::test_runner::RngSeed::Fixed(20261214), ..ProptestConfig::default() })]

    #[test]
    fn episodes_follow_the_generation_rules(seed in 0u64..100_000, rooms in 3usize..9) {
        check_rules(seed, rooms)?;
    }
}

/// A home where CI once found a view point whose object only the centre ray
/// reaches (the generator's own sample points include the centre).
#[test]
fn regression_home_48775() {
    check_rules(48775, 6).unwrap();
}

#[test]
fn the_ratio_rule_keeps_probability() {
    assert_eq!(ratio_sample_rate(0.98), 0.0);
    assert!((ratio_sample_rate(1.04) - 20.0 * 0.06 * 0.06).abs() < 1e-6);
    assert_eq!(ratio_sample_rate(0.5), 1.0, "capped at 1");
}
