//! Helpers shared by the navigation tests: scene pieces and an agent driven
//! by the greedy follower.

#![allow(dead_code)] // each test file uses its own share

use homeseek_geometry::InstanceId;
use homeseek_geometry::math::{FORWARD, yaw_rotation};
use homeseek_geometry::{Point3, TriMesh};
use homeseek_nav::{FollowerAction, GeodesicField, GreedyGeodesicFollower, NavMesh};

/// An axis-aligned box from `min` to `max`, faces wound outward.
pub fn cuboid(m: &mut TriMesh, min: [f32; 3], max: [f32; 3]) {
    let c = [90, 90, 90, 255];
    let base = m.num_vertices() as u32;
    for i in 0..8 {
        m.push_vertex(
            Point3::new(
                if i & 1 == 0 { min[0] } else { max[0] },
                if i & 2 == 0 { min[1] } else { max[1] },
                if i & 4 == 0 { min[2] } else { max[2] },
            ),
            c,
        );
    }
    for f in [
        [0, 4, 6, 2],
        [1, 3, 7, 5],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 2, 3, 1],
        [4, 5, 7, 6],
    ] {
        m.push_triangle([base + f[0], base + f[1], base + f[2]], InstanceId(2));
        m.push_triangle([base + f[0], base + f[2], base + f[3]], InstanceId(2));
    }
}

/// Where an agent driven by `f` ended: its position, whether the follower
/// said STOP, and the distance it walked.
pub struct Walk {
    pub end: Point3,
    pub stopped: bool,
    pub travelled: f32,
}

/// Drives an agent from `start` facing `yaw` with the follower's actions
/// (moves without sliding, as ObjectNav) for at most `steps` actions.
pub fn follow(
    nav: &NavMesh,
    field: &GeodesicField<'_>,
    f: &mut GreedyGeodesicFollower,
    start: Point3,
    mut yaw: f32,
    steps: usize,
) -> Walk {
    let mut pos = start;
    let mut travelled = 0.0;
    for _ in 0..steps {
        match f.next_action(nav, field, &pos, yaw).unwrap() {
            FollowerAction::Stop => {
                return Walk {
                    end: pos,
                    stopped: true,
                    travelled,
                };
            }
            FollowerAction::TurnLeft => yaw += f.turn,
            FollowerAction::TurnRight => yaw -= f.turn,
            FollowerAction::MoveForward => {
                let e = pos + yaw_rotation(yaw) * FORWARD * f.forward;
                let next = nav.try_step(&pos, &e, false).unwrap();
                travelled += (next - pos).norm();
                pos = next;
            }
        }
    }
    Walk {
        end: pos,
        stopped: false,
        travelled,
    }
}

/// The brute-force oracles' search: Dijkstra over `n` nodes from node 0,
/// with `sees(u, v)` deciding the edges and `len(u, v)` their lengths; the
/// distance to node 1 (infinite when unreachable).
pub fn dijkstra_to_second(
    n: usize,
    sees: impl Fn(usize, usize) -> bool,
    len: impl Fn(usize, usize) -> f32,
) -> f32 {
    let mut dist = vec![f32::INFINITY; n];
    let mut done = vec![false; n];
    dist[0] = 0.0;
    for _ in 0..n {
        let Some(u) = (0..n)
            .filter(|&i| !done[i])
            .min_by(|&i, &j| dist[i].total_cmp(&dist[j]))
        else {
            break;
        };
        if dist[u].is_infinite() || u == 1 {
            break;
        }
        done[u] = true;
        for v in 0..n {
            let d = dist[u] + len(u, v);
            // The cheap test first: only a shorter way needs the sight test.
            if !done[v] && d < dist[v] && sees(u, v) {
                dist[v] = d;
            }
        }
    }
    dist[1]
}
