//! The magic pointer: grab what the crosshair points at, release it where the
//! crosshair points.
//!
//! The paper's browser client and its Python trainer grab and drop with
//! different rules (2.0 m in code against the paper's 1.5 m; 2 or 4 lift
//! retries; an island test on the raw or the snapped point; a floor check in
//! one of them only). homeseek has one [`MagicPointer`] that every caller
//! (the browser, the server's replay, training and evaluation) uses, so a
//! recorded episode replays to the same poses.

use core::fmt;
use homeseek_geometry::InstanceId;

use homeseek_geometry::ObjectCategory;
use homeseek_geometry::math::{Point3, Pose, Vector3, is_finite_pose, yaw_of, yaw_rotation};

use crate::error::PhysicsError;
use crate::placement::{SupportPolygon, fit_footprint};
use crate::world::{PhysicsWorld, WorldHit};

/// Where the pointer is used from: the camera (the crosshair is its optical
/// axis, its −Z) and the agent's body (its feet and heading).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointerView {
    /// The camera's pose; it looks along its local −Z.
    pub camera: Pose,
    /// The agent's pose: its feet on the floor, facing its local −Z.
    pub agent: Pose,
}

/// Why a release did nothing; the held object stays held.
#[derive(Clone, Debug, PartialEq)]
pub enum DropBlocked {
    /// The object would still overlap something after every lift.
    Colliding {
        /// What it overlaps (instance id; 0 for the architecture).
        with: InstanceId,
        /// How many lifts were tried.
        lifts: u32,
    },
    /// Its footprint does not fit on the support the crosshair points at.
    DoesNotFit {
        /// The support's instance id.
        support: InstanceId,
    },
    /// The landing spot is on another floor than the agent.
    WrongFloor {
        /// Landing height minus the agent's feet height (metres).
        height_difference: f32,
    },
    /// Nothing below the drop point to land on.
    NoSupport,
    /// The caller's [`DropFilter`] refused the landing spot (for example, off
    /// the navigable island).
    Rejected(String),
}

impl fmt::Display for DropBlocked {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DropBlocked::Colliding { with, lifts } => write!(
                f,
                "the object would overlap instance {with} even after {lifts} lifts"
            ),
            DropBlocked::DoesNotFit { support } => {
                write!(
                    f,
                    "the object does not fit on the surface of instance {support}"
                )
            }
            DropBlocked::WrongFloor { height_difference } => write!(
                f,
                "the drop point is {height_difference:+.2} m from the agent's floor (another floor)"
            ),
            DropBlocked::NoSupport => write!(f, "there is nothing below the drop point"),
            DropBlocked::Rejected(why) => write!(f, "the landing spot was refused: {why}"),
        }
    }
}

/// What a grab or release did.
#[derive(Clone, Debug, PartialEq)]
pub enum PointerOutcome {
    /// The object is now held (and out of the world).
    Grabbed {
        /// Its instance id.
        instance_id: InstanceId,
        /// Its category.
        category: ObjectCategory,
    },
    /// The held object is back in the world; physics settles it from `pose`.
    Released {
        /// Its instance id.
        instance_id: InstanceId,
        /// Where it was put.
        pose: Pose,
        /// What it was put on or dropped over (instance id), if known.
        support: Option<InstanceId>,
    },
    /// The crosshair points at nothing within the grab distance.
    NothingInReach,
    /// The crosshair points at a pickable object beyond the grab distance.
    OutOfReach {
        /// The object.
        instance_id: InstanceId,
        /// How far it is (metres).
        distance: f32,
    },
    /// The crosshair points at something that cannot be picked up (static
    /// geometry, furniture, or a receptacle).
    NotPickable {
        /// What it points at.
        instance_id: InstanceId,
        /// Its category, if it has one.
        category: Option<ObjectCategory>,
    },
    /// A release was refused; the object stays held.
    DropBlocked(DropBlocked),
}

/// Decides whether a landing spot is acceptable; the tasks crate checks the
/// navmesh here (the paper requires a navigable island of radius ≥ 1.8 m).
pub trait DropFilter {
    /// `Ok` to accept the point where the object will land, or the reason not to.
    fn check(&self, landing: &Point3) -> Result<(), String>;
}

/// Accepts every landing spot.
#[derive(Clone, Copy, Debug, Default)]
pub struct AnyLanding;

impl DropFilter for AnyLanding {
    fn check(&self, _: &Point3) -> Result<(), String> {
        Ok(())
    }
}

impl<F: Fn(&Point3) -> Result<(), String>> DropFilter for F {
    fn check(&self, landing: &Point3) -> Result<(), String> {
        self(landing)
    }
}

/// The magic pointer with a one-slot inventory.
///
/// ```
/// use homeseek_geometry::procgen::{generate_home, HomeParams};
/// use homeseek_physics::{MagicPointer, PhysicsSettings, PhysicsWorld, PointerOutcome, PointerView};
/// use homeseek_geometry::math::{Pose, Point3};
/// let scene = generate_home(&HomeParams::default(), 3).unwrap();
/// let mut world = PhysicsWorld::from_scene(&scene, PhysicsSettings::default()).unwrap();
/// let mut pointer = MagicPointer::default();
/// // Looking straight up from the middle of a room points at the ceiling.
/// let camera = Pose::from_parts(nalgebra::Translation3::new(0.0, 1.5, 0.0),
///     nalgebra::UnitQuaternion::from_euler_angles(core::f32::consts::FRAC_PI_2, 0.0, 0.0));
/// let view = PointerView { camera, agent: Pose::identity() };
/// let outcome = pointer.grab(&mut world, &view).unwrap();
/// assert!(matches!(outcome, PointerOutcome::NothingInReach | PointerOutcome::NotPickable { .. }));
/// assert_eq!(pointer.held(), None);
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct MagicPointer {
    /// How far the crosshair reaches for grabbing and placing (1.5 m, the
    /// paper's figure; Habitat-Web's code used 2.0 m).
    pub distance: f32,
    /// With no surface within reach, the object is dropped this far in front
    /// of the agent (1.0 m, the paper's figure).
    pub fallback_distance: f32,
    /// ... from this height above the agent's feet (1.5 m, as Habitat-Web's
    /// `agentT·(0, 1.5, −1)`).
    pub fallback_height: f32,
    /// A colliding drop is lifted by this much per retry (0.25 m, Habitat-Web's).
    pub lift_step: f32,
    /// Retries of that lift (4, as the Python trainer; the browser used 2).
    pub lift_tries: u32,
    /// A landing farther than this above or below the agent's feet is on
    /// another floor and refused (1.6 m, the browser's rule).
    pub max_floor_delta: f32,
    /// Distance kept between a placed footprint and its support's edge (1 cm).
    pub edge_margin: f32,
    /// A hit surface whose normal has at least this upward component is a
    /// surface to rest on (0.9); steeper hits drop the object in front of them.
    pub min_support_normal: f32,
    held: Option<InstanceId>,
}

impl Default for MagicPointer {
    fn default() -> Self {
        MagicPointer {
            distance: 1.5,
            fallback_distance: 1.0,
            fallback_height: 1.5,
            lift_step: 0.25,
            lift_tries: 4,
            max_floor_delta: 1.6,
            edge_margin: 0.01,
            min_support_normal: 0.9,
            held: None,
        }
    }
}

/// Room left above a support when an object is placed on it (2 mm).
const PLACE_CLEARANCE: f32 = 0.002;
/// How far down a drop point looks for something to land on (metres).
const SUPPORT_SEARCH: f32 = 20.0;

impl MagicPointer {
    /// The held object's instance id.
    pub fn held(&self) -> Option<InstanceId> {
        self.held
    }

    /// Grab if nothing is held, else release: the paper's one `GRAB_RELEASE` action.
    pub fn grab_or_release(
        &mut self,
        world: &mut PhysicsWorld,
        view: &PointerView,
        filter: &dyn DropFilter,
    ) -> Result<PointerOutcome, PhysicsError> {
        match self.held {
            None => self.grab(world, view),
            Some(_) => self.release(world, view, filter),
        }
    }

    /// What the crosshair points at and how the pointer would treat it: the
    /// object a grab would take (for highlighting it, as the paper's client
    /// draws a box around it), or why not.
    pub fn aim(
        &self,
        world: &PhysicsWorld,
        view: &PointerView,
    ) -> Result<PointerOutcome, PhysicsError> {
        let (origin, dir) = crosshair(view)?;
        let Some(hit) = world.cast_ray(&origin, &dir, f32::MAX) else {
            return Ok(PointerOutcome::NothingInReach);
        };
        let pickable = hit.dynamic && !world.dynamic_is_receptacle(hit.instance_id);
        Ok(if hit.distance > self.distance {
            if pickable {
                PointerOutcome::OutOfReach {
                    instance_id: hit.instance_id,
                    distance: hit.distance,
                }
            } else {
                PointerOutcome::NothingInReach
            }
        } else if pickable {
            PointerOutcome::Grabbed {
                instance_id: hit.instance_id,
                category: world
                    .category_of(hit.instance_id)
                    .unwrap_or(ObjectCategory::Unlabeled),
            }
        } else {
            PointerOutcome::NotPickable {
                instance_id: hit.instance_id,
                category: world.category_of(hit.instance_id),
            }
        })
    }

    /// Takes the object under the crosshair, if it is the first thing the
    /// ray hits, is pickable and not a receptacle, and lies within
    /// [`MagicPointer::distance`]. Occlusion counts: the pointer does not
    /// reach through walls (Habitat-Web's took the nearest *object* hit,
    /// skipping the scene mesh in front of it).
    ///
    /// With something already held it does nothing and says
    /// [`PointerOutcome::NotPickable`] of... nothing: call
    /// [`MagicPointer::release`] or [`MagicPointer::grab_or_release`] instead.
    pub fn grab(
        &mut self,
        world: &mut PhysicsWorld,
        view: &PointerView,
    ) -> Result<PointerOutcome, PhysicsError> {
        if let Some(held) = self.held {
            return Ok(PointerOutcome::NotPickable {
                instance_id: held,
                category: world.category_of(held),
            });
        }
        let outcome = self.aim(world, view)?;
        if let PointerOutcome::Grabbed { instance_id, .. } = outcome {
            world.remove_body(instance_id)?;
            self.held = Some(instance_id);
        }
        Ok(outcome)
    }

    /// Puts the held object back into the world.
    ///
    /// 1. The crosshair ray within [`MagicPointer::distance`] picks the drop
    ///    point: on an upward surface (a table top, the floor) the object is
    ///    placed resting on it, at the footprint position nearest the hit that
    ///    lies wholly on the surface ([`fit_footprint`]); on a steep surface (a
    ///    wall, a cabinet's side) it is dropped just in front of it; with no hit,
    ///    it is dropped [`MagicPointer::fallback_distance`] in front of the
    ///    agent from [`MagicPointer::fallback_height`].
    /// 2. A landing more than [`MagicPointer::max_floor_delta`] from the
    ///    agent's floor is refused, and so is one the `filter` refuses.
    /// 3. An object that would overlap something is lifted by
    ///    [`MagicPointer::lift_step`] up to [`MagicPointer::lift_tries`] times,
    ///    then refused.
    ///
    /// The object keeps the upright orientation it had in the scene, turned
    /// with the agent's heading; when that footprint does not fit the
    /// surface, its scene heading and then a quarter turn of it are tried.
    /// On success physics settles it from there.
    pub fn release(
        &mut self,
        world: &mut PhysicsWorld,
        view: &PointerView,
        filter: &dyn DropFilter,
    ) -> Result<PointerOutcome, PhysicsError> {
        let Some(id) = self.held else {
            return Ok(PointerOutcome::NothingInReach);
        };
        let (origin, dir) = crosshair(view)?;
        let (bounds, spawn) = {
            let d = world
                .dynamics
                .get(&id)
                .ok_or(PhysicsError::UnknownObject(id))?;
            (d.local_aabb, d.spawn_pose)
        };
        // Upright as in the scene, yawed with the agent.
        let mut yaw = yaw_of(&spawn.rotation) + yaw_of(&view.agent.rotation);
        let radius = {
            let e = bounds.extents();
            0.5 * (e.x * e.x + e.z * e.z).sqrt()
        };
        let feet = view.agent.translation.vector;

        let hit = world.cast_ray(&origin, &dir, self.distance);
        // Where it goes: (origin of its frame, what it lands on, resting or falling).
        let (position, support) = match hit {
            Some(h) if h.normal.y >= self.min_support_normal => {
                // If it does not fit turned with the agent, try its scene
                // orientation and a quarter turn of it (long side along the
                // surface's), in that order.
                let spawn_yaw = yaw_of(&spawn.rotation);
                let candidates = [yaw, spawn_yaw, spawn_yaw + core::f32::consts::FRAC_PI_2];
                let mut fitted = None;
                for y in candidates {
                    match self.fit_on(world, &h, &bounds, y) {
                        Ok(c) => {
                            fitted = Some(Ok((c, y)));
                            break;
                        }
                        Err(blocked) => {
                            fitted.get_or_insert(Err(blocked));
                        }
                    }
                }
                let center = match fitted.expect("three candidates") {
                    Ok((c, y)) => {
                        yaw = y;
                        c
                    }
                    Err(blocked) => return Ok(PointerOutcome::DropBlocked(blocked)),
                };
                let y = h.point.y - bounds.min.y + PLACE_CLEARANCE;
                (
                    Point3::new(center[0], y, center[1]),
                    Some((h.instance_id, Point3::new(center[0], h.point.y, center[1]))),
                )
            }
            Some(h) => {
                // Steep: step back from the surface and let it fall.
                let back = h.point - dir * (radius + 0.02);
                let below = world.cast_ray(&back, &-Vector3::y(), SUPPORT_SEARCH);
                let Some(below) = below else {
                    return Ok(PointerOutcome::DropBlocked(DropBlocked::NoSupport));
                };
                let y = back.y.max(below.point.y - bounds.min.y + PLACE_CLEARANCE);
                (
                    Point3::new(back.x, y, back.z),
                    Some((below.instance_id, below.point)),
                )
            }
            None => {
                let fwd = view.agent.rotation * -Vector3::z();
                let flat = Vector3::new(fwd.x, 0.0, fwd.z);
                let flat = if flat.norm() > 1e-6 {
                    flat.normalize()
                } else {
                    -Vector3::z()
                };
                let p = Point3::new(
                    feet.x + flat.x * self.fallback_distance,
                    feet.y + self.fallback_height,
                    feet.z + flat.z * self.fallback_distance,
                );
                let below = world.cast_ray(&p, &-Vector3::y(), SUPPORT_SEARCH);
                let Some(below) = below else {
                    return Ok(PointerOutcome::DropBlocked(DropBlocked::NoSupport));
                };
                (p, Some((below.instance_id, below.point)))
            }
        };
        let landing = support.map(|s| s.1).unwrap_or(position);
        let dy = landing.y - feet.y;
        if dy.abs() > self.max_floor_delta {
            return Ok(PointerOutcome::DropBlocked(DropBlocked::WrongFloor {
                height_difference: dy,
            }));
        }
        if let Err(why) = filter.check(&landing) {
            return Ok(PointerOutcome::DropBlocked(DropBlocked::Rejected(why)));
        }
        let mut pose = Pose::from_parts(position.coords.into(), yaw_rotation(yaw));
        let mut lifts = 0;
        while let Some(with) = world.object_overlap_at(id, &pose) {
            if lifts >= self.lift_tries {
                return Ok(PointerOutcome::DropBlocked(DropBlocked::Colliding {
                    with,
                    lifts,
                }));
            }
            lifts += 1;
            pose.translation.vector.y += self.lift_step;
        }
        if !is_finite_pose(&pose) {
            return Err(PhysicsError::NotFinite {
                what: format!("release pose of object {id}"),
                value: format!("{pose:?}"),
            });
        }
        let mut dynamic = world
            .dynamics
            .remove(&id)
            .ok_or(PhysicsError::UnknownObject(id))?;
        world.insert_body(id, &mut dynamic, &pose);
        world.dynamics.insert(id, dynamic);
        self.held = None;
        Ok(PointerOutcome::Released {
            instance_id: id,
            pose,
            support: support.map(|s| s.0),
        })
    }

    /// The centre (x, z) for an object of local `bounds` at `yaw` resting on
    /// what `hit` struck, nearest the hit point.
    fn fit_on(
        &self,
        world: &PhysicsWorld,
        hit: &WorldHit,
        bounds: &homeseek_geometry::Aabb,
        yaw: f32,
    ) -> Result<[f32; 2], DropBlocked> {
        let target = [hit.point.x, hit.point.z];
        let Some(polygon) = world.support_polygon(hit) else {
            return Ok(target); // a dynamic object or an odd shape: aim where it points
        };
        let (s, c) = (libm::sinf(yaw), libm::cosf(yaw));
        // Rotating the frame by yaw about +y maps local (x, z) to
        // (c·x + s·z, −s·x + c·z).
        let footprint: Vec<[f32; 2]> = [
            (bounds.min.x, bounds.min.z),
            (bounds.max.x, bounds.min.z),
            (bounds.max.x, bounds.max.z),
            (bounds.min.x, bounds.max.z),
        ]
        .iter()
        .map(|&(x, z)| [c * x + s * z, -s * x + c * z])
        .collect();
        fit_footprint(&polygon, &footprint, target, self.edge_margin).ok_or(
            DropBlocked::DoesNotFit {
                support: hit.instance_id,
            },
        )
    }
}

/// The crosshair ray of a view, checked.
fn crosshair(view: &PointerView) -> Result<(Point3, Vector3), PhysicsError> {
    for (what, pose) in [("camera pose", &view.camera), ("agent pose", &view.agent)] {
        if !is_finite_pose(pose) {
            return Err(PhysicsError::NotFinite {
                what: what.into(),
                value: format!("{pose:?}"),
            });
        }
    }
    let origin = Point3::from(view.camera.translation.vector);
    Ok((origin, view.camera.rotation * -Vector3::z()))
}

impl PhysicsWorld {
    /// The support polygon under a hit on static geometry: the declared
    /// surface containing the hit, else the outline of the part's upward
    /// triangles at the hit's height.
    pub(crate) fn support_polygon(&self, hit: &WorldHit) -> Option<SupportPolygon> {
        let part = self.statics.get(&hit.instance_id)?;
        let p = hit.point;
        for s in &part.surfaces {
            let a = s.aabb;
            if (s.height() - p.y).abs() <= 0.02
                && p.x >= a.min.x - 1e-3
                && p.x <= a.max.x + 1e-3
                && p.z >= a.min.z - 1e-3
                && p.z <= a.max.z + 1e-3
            {
                return Some(SupportPolygon::from_surface(s));
            }
        }
        SupportPolygon::from_triangles(&part.top_triangles, p.y)
    }

    /// Whether a dynamic object is a receptacle (and so not grabbable).
    pub(crate) fn dynamic_is_receptacle(&self, instance_id: InstanceId) -> bool {
        self.dynamics
            .get(&instance_id)
            .is_some_and(|d| d.receptacle)
    }
}
