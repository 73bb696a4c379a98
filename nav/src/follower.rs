//! Habitat's `GreedyGeodesicFollower`: picks actions that follow the
//! geodesic to a goal, scoring short turn-then-forward primitives.

use alloc::collections::VecDeque;
use alloc::vec::Vec;

use homeseek_geometry::Point3;
use homeseek_geometry::math::{FORWARD, yaw_rotation};

use crate::error::NavError;
use crate::field::GeodesicField;
use crate::motion::collided;
use crate::navmesh::NavMesh;

/// A navigation action of the follower.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FollowerAction {
    /// The goal is within the goal radius.
    Stop,
    /// Move forward by the forward amount.
    MoveForward,
    /// Turn left by the turn amount.
    TurnLeft,
    /// Turn right by the turn amount.
    TurnRight,
}

/// The follower's parameters and memory (for the thrashing fix).
///
/// Defaults are Habitat's for ObjectNav motion: forward 0.25 m, turns of 30°,
/// goal radius `0.75 × forward`, obstacle threshold 0.2 m, collision cost
/// 0.25, thrashing fix after 16 alternating turns, no sliding.
#[derive(Clone, Debug)]
pub struct GreedyGeodesicFollower {
    /// Forward step (m).
    pub forward: f32,
    /// Turn step (radians).
    pub turn: f32,
    /// STOP when the geodesic to the goal is below this (m).
    pub goal_radius: f32,
    /// Whether moves slide along walls.
    pub sliding: bool,
    /// Penalise ending a move closer than this to a wall (m).
    pub close_to_obstacle: f32,
    /// Penalty of a move that collides.
    pub collision_cost: f32,
    /// Commit to a whole primitive after this many alternating turns (0: never).
    pub thrashing_threshold: usize,
    history: Vec<FollowerAction>,
    queue: VecDeque<FollowerAction>,
}

impl Default for GreedyGeodesicFollower {
    fn default() -> Self {
        GreedyGeodesicFollower {
            forward: 0.25,
            turn: 30f32.to_radians(),
            goal_radius: 0.75 * 0.25,
            sliding: false,
            close_to_obstacle: 0.2,
            collision_cost: 0.25,
            thrashing_threshold: 16,
            history: Vec::new(),
            queue: VecDeque::new(),
        }
    }
}

impl GreedyGeodesicFollower {
    /// A follower that stops within `goal_radius` of the goals.
    pub fn with_goal_radius(goal_radius: f32) -> Self {
        GreedyGeodesicFollower {
            goal_radius,
            ..Self::default()
        }
    }

    /// The ObjectNav follower: it says STOP only when the geodesic to the
    /// nearest goal (view point) is below ObjectNav's success distance,
    /// 0.1 m, so a STOP is always a success. (Habitat's default radius,
    /// 0.1875 m, lets its shortest paths stop where the episode fails.)
    pub fn objectnav() -> Self {
        Self::with_goal_radius(0.1)
    }

    /// Forgets past actions (call at the start of an episode).
    pub fn reset(&mut self) {
        self.history.clear();
        self.queue.clear();
    }

    fn thrashing(&self) -> bool {
        let n = self.thrashing_threshold;
        if n == 0 || self.history.len() < n {
            return false;
        }
        let tail = &self.history[self.history.len() - n..];
        tail.windows(2).all(|w| {
            matches!(
                (w[0], w[1]),
                (FollowerAction::TurnLeft, FollowerAction::TurnRight)
                    | (FollowerAction::TurnRight, FollowerAction::TurnLeft)
            )
        })
    }

    /// The next action for an agent at `position` facing `yaw` (radians about
    /// +Y, 0 facing -Z), toward the goals of `field`.
    ///
    /// Candidates are `[LEFT]*k + [FORWARD]` and `[RIGHT]*k + [FORWARD]` for
    /// `k·turn < π`, each simulated through [`PolyMesh::try_step`](crate::PolyMesh::try_step) and scored
    /// `(geo − geo_after)/forward − 0.0125·k − collision_cost·collided −
    /// 0.05·(wall within close_to_obstacle)`; the best (above −0.25) gives the
    /// first action. An unreachable goal, or no acceptable candidate, is an error.
    pub fn next_action(
        &mut self,
        nav: &NavMesh,
        field: &GeodesicField<'_>,
        position: &Point3,
        yaw: f32,
    ) -> Result<FollowerAction, NavError> {
        if let Some(a) = self.queue.pop_front() {
            self.history.push(a);
            return Ok(a);
        }
        let geo = field.distance(position)?;
        if !geo.is_finite() {
            return Err(NavError::Unreachable);
        }
        if geo < self.goal_radius {
            self.history.push(FollowerAction::Stop);
            return Ok(FollowerAction::Stop);
        }
        let mut best: (f32, Option<(FollowerAction, usize)>) = (-0.25, None);
        let mut k = 0usize;
        'search: while (k as f32) * self.turn < core::f32::consts::PI {
            let dirs: &[(FollowerAction, f32)] = if k == 0 {
                &[(FollowerAction::MoveForward, 0.0)]
            } else {
                &[
                    (FollowerAction::TurnLeft, 1.0),
                    (FollowerAction::TurnRight, -1.0),
                ]
            };
            for &(first, sign) in dirs {
                let heading = yaw + sign * k as f32 * self.turn;
                let end = position + yaw_rotation(heading) * FORWARD * self.forward;
                let after = nav.try_step(position, &end, self.sliding)?;
                let hit = collided(position, &end, &after);
                let geo_after = field.distance(&after)?;
                let mut reward = (geo - geo_after) / self.forward - 0.0125 * k as f32;
                if hit {
                    reward -= self.collision_cost;
                }
                if nav.distance_to_closest_obstacle(&after, 0.22)? < self.close_to_obstacle {
                    reward -= 0.05;
                }
                if reward > best.0 {
                    best = (reward, Some((first, k)));
                    if reward > 0.99 {
                        break 'search;
                    }
                }
            }
            k += 1;
        }
        let Some((first, k)) = best.1 else {
            return Err(NavError::NoProgress);
        };
        if k > 0 && self.thrashing() {
            // Commit to the whole primitive: the remaining turns, then forward.
            for _ in 1..k {
                self.queue.push_back(first);
            }
            self.queue.push_back(FollowerAction::MoveForward);
        }
        self.history.push(first);
        Ok(first)
    }
}
