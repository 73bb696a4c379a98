//! The rigid-body world: static scene geometry and dynamic objects.

use homeseek_geometry::InstanceId;
use std::collections::BTreeMap;

use homeseek_geometry::convert::{
    point_from_parry, point_to_parry, pose_from_parry, pose_to_parry,
};
use homeseek_geometry::math::{Point3, Pose, Vector3, is_finite_point, is_finite_pose};
use homeseek_geometry::{Aabb, ObjectCategory, Scene, Surface};
use rapier3d::math::Vector as RVector;
use rapier3d::parry::query::Ray;
use rapier3d::prelude::{
    BoundingVolume, ColliderBuilder, RigidBodyBuilder, RigidBodyHandle, SharedShape, TriMeshFlags,
};

use crate::error::PhysicsError;
use crate::object::hull_shapes;
pub use crate::object::{ObjectSpec, ObjectState};
use crate::settings::PhysicsSettings;

/// What a ray hit in the world.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WorldHit {
    /// The instance id of what was hit ([`InstanceId::NONE`] for unlabelled static triangles).
    pub instance_id: InstanceId,
    /// Distance along the (unit) ray.
    pub distance: f32,
    /// The hit point.
    pub point: Point3,
    /// The surface normal there (unit).
    pub normal: Vector3,
    /// Whether a dynamic object was hit (else static geometry).
    pub dynamic: bool,
}

/// What is known of a static part of the scene.
#[derive(Clone, Debug)]
pub(crate) struct StaticPart {
    pub(crate) category: Option<ObjectCategory>,
    pub(crate) receptacle: bool,
    pub(crate) surfaces: Vec<Surface>,
    /// Its upward-facing triangles (normal y > 0.95), for support polygons.
    pub(crate) top_triangles: Vec<[Point3; 3]>,
}

/// A dynamic object, in the world or held.
#[derive(Clone, Debug)]
pub(crate) struct Dynamic {
    pub(crate) category: ObjectCategory,
    pub(crate) shape: SharedShape,
    /// A slightly shrunk copy of the hull for overlap tests, so resting
    /// contact does not count as overlap.
    pub(crate) probe: SharedShape,
    /// Bounds of the hull in the object's frame.
    pub(crate) local_aabb: Aabb,
    pub(crate) mass: Option<f32>,
    pub(crate) receptacle: bool,
    pub(crate) spawn_pose: Pose,
    /// The last pose known to be sane (the explosion guard restores it).
    pub(crate) pose: Pose,
    pub(crate) body: Option<RigidBodyHandle>,
}

/// Speeds above this (m/s) are treated as a solver blow-up and undone.
const MAX_SANE_SPEED: f32 = 50.0;

/// A deterministic rapier3d world built from a [`Scene`].
///
/// Static architecture and furniture are fixed triangle-mesh colliders, one
/// per object (so a ray hit names its instance); pickable objects are
/// dynamic bodies with convex-hull colliders. Bodies and colliders are
/// inserted in instance-id order and rapier's `enhanced-determinism` is on, so
/// the same scene and calls give bit-identical poses on every run and target.
///
/// ```
/// use homeseek_geometry::procgen::{generate_home, HomeParams};
/// use homeseek_physics::{PhysicsSettings, PhysicsWorld};
/// let scene = generate_home(&HomeParams::default(), 3).unwrap();
/// let mut world = PhysicsWorld::from_scene(&scene, PhysicsSettings::default()).unwrap();
/// let before = world.objects();
/// for _ in 0..20 {
///     world.step(); // 20 ticks of 50 ms
/// }
/// // Objects rest where the generator put them: they barely move.
/// for (a, b) in before.iter().zip(world.objects()) {
///     assert!((a.pose.translation.vector - b.pose.translation.vector).norm() < 0.02);
/// }
/// ```
pub struct PhysicsWorld {
    pub(crate) settings: PhysicsSettings,
    pub(crate) world: rapier3d::prelude::PhysicsWorld,
    pub(crate) statics: BTreeMap<InstanceId, StaticPart>,
    pub(crate) dynamics: BTreeMap<InstanceId, Dynamic>,
    ticks: u64,
}

impl core::fmt::Debug for PhysicsWorld {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("PhysicsWorld")
            .field("settings", &self.settings)
            .field("static_parts", &self.statics.len())
            .field("dynamic_objects", &self.dynamics.len())
            .field("ticks", &self.ticks)
            .finish()
    }
}

impl PhysicsWorld {
    /// An empty world (no static geometry) with these settings.
    pub fn new(settings: PhysicsSettings) -> Result<Self, PhysicsError> {
        settings.validate()?;
        let mut world = rapier3d::prelude::PhysicsWorld::new();
        world.gravity = RVector::new(0.0, settings.gravity, 0.0);
        world.integration_parameters.dt = settings.tick / settings.substeps as f32;
        world.integration_parameters.min_ccd_dt = world.integration_parameters.dt / 100.0;
        Ok(PhysicsWorld {
            settings,
            world,
            statics: BTreeMap::new(),
            dynamics: BTreeMap::new(),
            ticks: 0,
        })
    }

    /// Builds the world of a scene: every non-pickable object and the
    /// unlabelled triangles become static colliders, every pickable object a
    /// dynamic body starting where the scene has it.
    ///
    /// A pickable object that starts inside something is lifted in
    /// [`PhysicsSettings::spawn_lift_step`] steps (the documented fix-up for
    /// objects sunk into their support); if it still overlaps after
    /// [`PhysicsSettings::spawn_lift_tries`], the build fails with
    /// [`PhysicsError::SpawnBlocked`] naming it.
    pub fn from_scene(scene: &Scene, settings: PhysicsSettings) -> Result<Self, PhysicsError> {
        let mut world = PhysicsWorld::new(settings)?;
        let mesh = &scene.mesh;
        let mut owned = vec![false; mesh.num_triangles()];
        for object in &scene.objects {
            if object.triangles.end > mesh.num_triangles() {
                return Err(PhysicsError::StaticGeometry {
                    what: format!("object {}", object.instance_id),
                    problem: format!(
                        "triangle range {:?} beyond the mesh's {} triangles",
                        object.triangles,
                        mesh.num_triangles()
                    ),
                });
            }
            for t in object.triangles.clone() {
                owned[t] = true;
            }
        }
        let loose: Vec<usize> = (0..mesh.num_triangles()).filter(|&t| !owned[t]).collect();
        if !loose.is_empty() {
            world.add_static(scene, InstanceId::NONE, None, false, &[], loose)?;
        }
        for object in scene.objects.iter().filter(|o| !o.pickable) {
            world.add_static(
                scene,
                object.instance_id,
                Some(object.category),
                object.receptacle,
                &object.surfaces,
                object.triangles.clone().collect(),
            )?;
        }
        for object in scene.objects.iter().filter(|o| o.pickable) {
            let spec = ObjectSpec::from_scene_object(scene, object.instance_id)?;
            world.spawn(spec)?;
        }
        Ok(world)
    }

    fn add_static(
        &mut self,
        scene: &Scene,
        instance_id: InstanceId,
        category: Option<ObjectCategory>,
        receptacle: bool,
        surfaces: &[Surface],
        triangles: Vec<usize>,
    ) -> Result<(), PhysicsError> {
        let what = || match category {
            Some(c) => format!("object {instance_id} ({})", c.name()),
            None => "the architecture".to_string(),
        };
        let mesh = &scene.mesh;
        let mut vertices = Vec::with_capacity(triangles.len() * 3);
        let mut indices = Vec::with_capacity(triangles.len());
        let mut top_triangles = Vec::new();
        for &t in &triangles {
            let tri = mesh.triangle(t);
            if !tri.iter().all(is_finite_point) {
                return Err(PhysicsError::StaticGeometry {
                    what: what(),
                    problem: format!("triangle {t} has a non-finite vertex"),
                });
            }
            let n = (tri[1] - tri[0]).cross(&(tri[2] - tri[0]));
            let area2 = n.norm();
            if area2 <= 1e-12 {
                continue; // degenerate: no surface to collide with
            }
            if n.y / area2 > 0.95 {
                top_triangles.push(tri);
            }
            let base = vertices.len() as u32;
            vertices.extend(tri.iter().map(point_to_parry));
            indices.push([base, base + 1, base + 2]);
        }
        if indices.is_empty() {
            return Ok(());
        }
        // ORIENTED gives pseudo-normals: solid inside/outside tests (an
        // object spawned wholly inside a wall) and one-sided contacts.
        let flags = TriMeshFlags::MERGE_DUPLICATE_VERTICES | TriMeshFlags::ORIENTED;
        let builder =
            ColliderBuilder::trimesh_with_flags(vertices, indices, flags).map_err(|e| {
                PhysicsError::StaticGeometry {
                    what: what(),
                    problem: format!("{e:?}"),
                }
            })?;
        let collider = builder
            .friction(self.settings.friction)
            .restitution(self.settings.restitution)
            .user_data(u128::from(instance_id.get()));
        self.world.insert_collider(collider, None);
        self.statics.insert(
            instance_id,
            StaticPart {
                category,
                receptacle,
                surfaces: surfaces.to_vec(),
                top_triangles,
            },
        );
        Ok(())
    }

    /// Adds a dynamic object.
    ///
    /// Its collider is the convex hull of `spec.points`; points that span no
    /// volume (a flat or linear object) get the documented fix-up of a box
    /// around them at least 1 cm thick. It must not start inside anything:
    /// see [`PhysicsWorld::from_scene`] for the lift fix-up.
    pub fn spawn(&mut self, spec: ObjectSpec) -> Result<(), PhysicsError> {
        let id = spec.instance_id;
        if id.is_none() || self.statics.contains_key(&id) || self.dynamics.contains_key(&id) {
            return Err(PhysicsError::DuplicateInstance(id));
        }
        if !is_finite_pose(&spec.pose) {
            return Err(PhysicsError::NotFinite {
                what: format!("spawn pose of object {id}"),
                value: format!("{:?}", spec.pose),
            });
        }
        if let Some(p) = spec.points.iter().find(|p| !is_finite_point(p)) {
            return Err(PhysicsError::NotFinite {
                what: format!("shape point of object {id}"),
                value: format!("{p:?}"),
            });
        }
        if spec.points.is_empty() {
            return Err(PhysicsError::DegenerateShape {
                instance_id: id,
                problem: "no points".into(),
            });
        }
        if let Some(m) = spec.mass
            && !(m.is_finite() && m > 0.0)
        {
            return Err(PhysicsError::InvalidMass {
                instance_id: id,
                mass: m,
            });
        }
        let (shape, probe, local_aabb) = hull_shapes(&spec.points);
        let mut dynamic = Dynamic {
            category: spec.category,
            shape,
            probe,
            local_aabb,
            mass: spec.mass,
            receptacle: spec.receptacle,
            spawn_pose: spec.pose,
            pose: spec.pose,
            body: None,
        };
        let mut pose = spec.pose;
        let mut lifted = 0.0;
        let mut tries = 0;
        while let Some(blocker) = self.overlap(dynamic.probe.as_ref(), &pose, None) {
            if tries >= self.settings.spawn_lift_tries {
                return Err(PhysicsError::SpawnBlocked {
                    instance_id: id,
                    blocker: self.describe(blocker),
                    lifted_m: lifted,
                });
            }
            tries += 1;
            lifted += self.settings.spawn_lift_step;
            pose.translation.vector.y += self.settings.spawn_lift_step;
        }
        dynamic.pose = pose;
        self.insert_body(id, &mut dynamic, &pose);
        self.dynamics.insert(id, dynamic);
        Ok(())
    }

    /// Puts a dynamic object's body into the world at `pose`, at rest.
    pub(crate) fn insert_body(&mut self, id: InstanceId, dynamic: &mut Dynamic, pose: &Pose) {
        let body = RigidBodyBuilder::dynamic()
            .pose(pose_to_parry(pose))
            .ccd_enabled(self.settings.ccd)
            .user_data(u128::from(id.get()));
        let mut collider = ColliderBuilder::new(dynamic.shape.clone())
            .friction(self.settings.friction)
            .restitution(self.settings.restitution)
            .user_data(u128::from(id.get()));
        collider = match dynamic.mass {
            Some(m) => collider.mass(m),
            None => collider.density(self.settings.density),
        };
        let (handle, _) = self.world.insert(body, collider);
        dynamic.body = Some(handle);
        dynamic.pose = *pose;
    }

    /// Takes a dynamic object's body out of the world (it keeps its last pose).
    pub(crate) fn remove_body(&mut self, id: InstanceId) -> Result<(), PhysicsError> {
        let dynamic = self
            .dynamics
            .get_mut(&id)
            .ok_or(PhysicsError::UnknownObject(id))?;
        if let Some(handle) = dynamic.body.take() {
            if let Some(body) = self.world.bodies.get(handle) {
                dynamic.pose = pose_from_parry(body.position());
            }
            self.world.remove_body(handle);
        }
        Ok(())
    }

    /// The settings it runs with.
    pub fn settings(&self) -> &PhysicsSettings {
        &self.settings
    }

    /// Ticks stepped so far.
    pub fn ticks(&self) -> u64 {
        self.ticks
    }

    /// Advances one tick ([`PhysicsSettings::tick`], 50 ms by default) in
    /// [`PhysicsSettings::substeps`] rapier steps.
    ///
    /// A body whose pose turns non-finite or whose speed exceeds 50 m/s (a
    /// solver blow-up, which should not happen with sane input) is put back at
    /// its last sane pose, at rest: the world never explodes.
    pub fn step(&mut self) {
        for _ in 0..self.settings.substeps {
            self.world.step();
        }
        self.ticks += 1;
        for dynamic in self.dynamics.values_mut() {
            let Some(handle) = dynamic.body else { continue };
            let Some(body) = self.world.bodies.get_mut(handle) else {
                continue;
            };
            let pose = pose_from_parry(body.position());
            let speed = body.linvel().length();
            if is_finite_pose(&pose) && speed.is_finite() && speed <= MAX_SANE_SPEED {
                dynamic.pose = pose;
            } else {
                body.set_position(pose_to_parry(&dynamic.pose), true);
                body.set_linvel(RVector::ZERO, true);
                body.set_angvel(RVector::ZERO, true);
            }
        }
    }

    /// Steps whole ticks covering `seconds` (rounded to the nearest tick, at least one).
    pub fn step_for(&mut self, seconds: f32) {
        let n = (seconds / self.settings.tick).round().max(1.0) as u64;
        for _ in 0..n {
            self.step();
        }
    }

    /// Every dynamic object's state, in instance-id order.
    pub fn objects(&self) -> Vec<ObjectState> {
        self.dynamics
            .iter()
            .map(|(&id, d)| self.state_of(id, d))
            .collect()
    }

    /// One dynamic object's state.
    pub fn object(&self, instance_id: InstanceId) -> Option<ObjectState> {
        self.dynamics
            .get(&instance_id)
            .map(|d| self.state_of(instance_id, d))
    }

    fn state_of(&self, instance_id: InstanceId, d: &Dynamic) -> ObjectState {
        let body = d.body.and_then(|h| self.world.bodies.get(h));
        ObjectState {
            instance_id,
            category: d.category,
            pose: body.map_or(d.pose, |b| pose_from_parry(b.position())),
            spawn_pose: d.spawn_pose,
            held: d.body.is_none(),
            sleeping: body.is_none_or(|b| b.is_sleeping()),
        }
    }

    /// The bounds of a dynamic object's hull in its own frame.
    pub fn object_local_bounds(&self, instance_id: InstanceId) -> Option<Aabb> {
        self.dynamics.get(&instance_id).map(|d| d.local_aabb)
    }

    /// Whether every dynamic object in the world is at rest.
    pub fn at_rest(&self) -> bool {
        self.objects().iter().all(|o| o.sleeping)
    }

    /// An FNV-1a hash of the bits of every object's pose: equal hashes mean
    /// bit-identical worlds (used by the replay and cross-target checks).
    pub fn state_hash(&self) -> u64 {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        let mut eat = |x: u32| {
            for b in x.to_le_bytes() {
                h ^= b as u64;
                h = h.wrapping_mul(0x0100_0000_01b3);
            }
        };
        for o in self.objects() {
            eat(o.instance_id.get());
            let t = o.pose.translation.vector;
            let q = o.pose.rotation.quaternion();
            for v in [t.x, t.y, t.z, q.i, q.j, q.k, q.w] {
                eat(v.to_bits());
            }
            eat(o.held as u32);
        }
        h
    }

    /// The first thing a ray hits within `max_distance`, static or dynamic.
    ///
    /// `direction` need not be unit length. Ties go to the lower instance id,
    /// so the answer does not depend on collider storage order.
    pub fn cast_ray(
        &self,
        origin: &Point3,
        direction: &Vector3,
        max_distance: f32,
    ) -> Option<WorldHit> {
        let norm = direction.norm();
        if !(is_finite_point(origin) && norm.is_finite() && norm > 0.0) {
            return None;
        }
        let d = direction / norm;
        let ray = Ray::new(point_to_parry(origin), RVector::new(d.x, d.y, d.z));
        let mut best: Option<WorldHit> = None;
        for (_, co) in self.world.colliders.iter() {
            let Some(hit) =
                co.shape()
                    .cast_ray_and_get_normal(co.position(), &ray, max_distance, true)
            else {
                continue;
            };
            let id = InstanceId(co.user_data as u32);
            let better = best.is_none_or(|b| {
                hit.time_of_impact < b.distance
                    || (hit.time_of_impact == b.distance && id < b.instance_id)
            });
            if better {
                let n = hit.normal;
                best = Some(WorldHit {
                    instance_id: id,
                    distance: hit.time_of_impact,
                    point: point_from_parry(ray.point_at(hit.time_of_impact)),
                    normal: Vector3::new(n.x, n.y, n.z),
                    dynamic: co.parent().is_some(),
                });
            }
        }
        best
    }

    /// The first collider (its instance id) that `shape` at `pose` overlaps,
    /// skipping the dynamic object `skip`; `None` when it is free.
    pub(crate) fn overlap(
        &self,
        shape: &dyn rapier3d::prelude::Shape,
        pose: &Pose,
        skip: Option<InstanceId>,
    ) -> Option<InstanceId> {
        let pos = pose_to_parry(pose);
        let aabb = shape.compute_aabb(&pos);
        let mut found: Option<InstanceId> = None;
        for (_, co) in self.world.colliders.iter() {
            let id = InstanceId(co.user_data as u32);
            if Some(id) == skip && co.parent().is_some() {
                continue;
            }
            if !aabb.intersects(&co.compute_aabb()) {
                continue;
            }
            let touching =
                rapier3d::parry::query::intersection_test(&pos, shape, co.position(), co.shape())
                    .is_ok_and(|r| r.intersecting);
            // Wholly inside a closed static part touches none of its triangles.
            let inside = || {
                co.parent().is_none() && co.shape().contains_point(co.position(), pos.translation)
            };
            let hit = touching || inside();
            if hit && found.is_none_or(|f| id < f) {
                found = Some(id);
            }
        }
        found
    }

    /// The first dynamic object (its instance id) that `shape` at `pose` overlaps.
    pub(crate) fn overlap_dynamic(
        &self,
        shape: &dyn rapier3d::prelude::Shape,
        pose: &Pose,
    ) -> Option<InstanceId> {
        let pos = pose_to_parry(pose);
        let aabb = shape.compute_aabb(&pos);
        let mut found: Option<InstanceId> = None;
        for d in self.dynamics.values() {
            let Some(body) = d.body.and_then(|h| self.world.bodies.get(h)) else {
                continue;
            };
            for &ch in body.colliders() {
                let Some(co) = self.world.colliders.get(ch) else {
                    continue;
                };
                let id = InstanceId(co.user_data as u32);
                if aabb.intersects(&co.compute_aabb())
                    && rapier3d::parry::query::intersection_test(
                        &pos,
                        shape,
                        co.position(),
                        co.shape(),
                    )
                    .is_ok_and(|r| r.intersecting)
                    && found.is_none_or(|f| id < f)
                {
                    found = Some(id);
                }
            }
        }
        found
    }

    /// Whether a dynamic object's hull would overlap anything at `pose`
    /// (resting contact does not count); returns what it overlaps.
    pub fn object_overlap_at(&self, instance_id: InstanceId, pose: &Pose) -> Option<InstanceId> {
        let d = self.dynamics.get(&instance_id)?;
        self.overlap(d.probe.as_ref(), pose, Some(instance_id))
    }

    /// Human words for a collider's owner, for errors and reasons.
    pub(crate) fn describe(&self, instance_id: InstanceId) -> String {
        if let Some(s) = self.statics.get(&instance_id) {
            return match s.category {
                Some(c) => format!("object {instance_id} ({})", c.name()),
                None => "the architecture".into(),
            };
        }
        match self.dynamics.get(&instance_id) {
            Some(d) => format!("object {instance_id} ({})", d.category.name()),
            None => format!("object {instance_id}"),
        }
    }

    /// The category of an instance, static or dynamic.
    pub fn category_of(&self, instance_id: InstanceId) -> Option<ObjectCategory> {
        self.dynamics
            .get(&instance_id)
            .map(|d| d.category)
            .or_else(|| self.statics.get(&instance_id).and_then(|s| s.category))
    }

    /// Whether an instance is static geometry (architecture or furniture).
    pub fn is_static(&self, instance_id: InstanceId) -> bool {
        self.statics.contains_key(&instance_id)
    }

    /// Whether an instance is a receptacle (static or dynamic).
    pub fn is_receptacle(&self, instance_id: InstanceId) -> bool {
        self.statics.get(&instance_id).is_some_and(|s| s.receptacle)
            || self
                .dynamics
                .get(&instance_id)
                .is_some_and(|d| d.receptacle)
    }

    /// Moves a dynamic object that is in the world (not held) to `pose`, at
    /// rest: an episode that starts the object somewhere else than the scene
    /// has it. Its spawn pose stays the scene's, so
    /// [`ObjectState::displacement`](crate::ObjectState::displacement) still maps
    /// its scene triangles to where it is. A pose where its hull would overlap
    /// anything (resting contact does not count) is refused with
    /// [`PhysicsError::SpawnBlocked`] naming the blocker, and nothing changes.
    ///
    /// ```
    /// use homeseek_geometry::procgen::{generate_home, HomeParams};
    /// use homeseek_physics::{PhysicsSettings, PhysicsWorld};
    /// let scene = generate_home(&HomeParams::default(), 3).unwrap();
    /// let mut world = PhysicsWorld::from_scene(&scene, PhysicsSettings::default()).unwrap();
    /// let (o, other) = (world.objects()[0], world.objects()[1]);
    /// // Where another object is: refused, naming it; the object stays.
    /// let e = world.place_object(o.instance_id, &other.pose).unwrap_err();
    /// assert!(e.to_string().contains(&format!("object {}", other.instance_id)), "{e}");
    /// assert_eq!(world.object(o.instance_id).unwrap().pose, o.pose);
    /// // 1 cm up: fine.
    /// let mut up = o.pose;
    /// up.translation.vector.y += 0.01;
    /// world.place_object(o.instance_id, &up).unwrap();
    /// assert_eq!(world.object(o.instance_id).unwrap().pose, up);
    /// ```
    pub fn place_object(
        &mut self,
        instance_id: InstanceId,
        pose: &Pose,
    ) -> Result<(), PhysicsError> {
        if !is_finite_pose(pose) {
            return Err(PhysicsError::NotFinite {
                what: format!("placement of object {instance_id}"),
                value: format!("{pose:?}"),
            });
        }
        let d = self
            .dynamics
            .get(&instance_id)
            .ok_or(PhysicsError::UnknownObject(instance_id))?;
        if d.body.is_none() {
            return Err(PhysicsError::UnknownObject(instance_id));
        }
        if let Some(blocker) = self.overlap(d.probe.as_ref(), pose, Some(instance_id)) {
            return Err(PhysicsError::SpawnBlocked {
                instance_id,
                blocker: self.describe(blocker),
                lifted_m: 0.0,
            });
        }
        self.remove_body(instance_id)?;
        let mut dynamic = self
            .dynamics
            .remove(&instance_id)
            .ok_or(PhysicsError::UnknownObject(instance_id))?;
        self.insert_body(instance_id, &mut dynamic, pose);
        self.dynamics.insert(instance_id, dynamic);
        Ok(())
    }

    /// Sets a dynamic object's velocity (a push or a throw) and wakes it.
    pub fn set_object_velocity(
        &mut self,
        instance_id: InstanceId,
        linear: &Vector3,
    ) -> Result<(), PhysicsError> {
        if !homeseek_geometry::math::is_finite_vector(linear) {
            return Err(PhysicsError::NotFinite {
                what: format!("velocity of object {instance_id}"),
                value: format!("{linear:?}"),
            });
        }
        let d = self
            .dynamics
            .get(&instance_id)
            .ok_or(PhysicsError::UnknownObject(instance_id))?;
        let body = d
            .body
            .and_then(|h| self.world.bodies.get_mut(h))
            .ok_or(PhysicsError::UnknownObject(instance_id))?;
        body.set_linvel(RVector::new(linear.x, linear.y, linear.z), true);
        Ok(())
    }
}
