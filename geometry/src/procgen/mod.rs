//! Procedural homes: homeseek's embedded dataset.
//!
//! [`generate_home`] turns parameters and a seed into a furnished, semantically
//! annotated [`Scene`]. The same parameters and seed give the same scene, bit
//! for bit, on every target.
//!
//! How a home is made:
//! 1. **Floor plan** ([`floorplan`]): `rooms` typed rooms tile a rectangle by
//!    recursive area-balanced splits; doors join them along a random spanning
//!    tree of the adjacency graph (plus a few loops), so every room is reachable.
//! 2. **Architecture**: a floor and ceiling slab per room, walls on every room
//!    boundary with door gaps, lintels and door frames.
//! 3. **Furniture** with semantic priors per room kind (beds in bedrooms,
//!    toilets in bathrooms, ...), placed against walls, in corners, free, on
//!    walls, around tables or on receptacle surfaces. Every placement is
//!    accepted only if it stays inside its room, touches no other object,
//!    leaves door approaches clear, keeps the free floor one connected piece
//!    and leaves walkable floor within 1 m of every object (checked on a
//!    conservative [`walkable::WalkGrid`]).
//! 4. **Small pickable objects** (mugs, cans, books, ...) on receptacles, for
//!    Pick-and-Place.
//!
//! Homes have one storey unless [`HomeParams::storeys`] asks for two or
//! three. Then every storey has `rooms` rooms tiling the same footprint (the
//! ground floor's program, then bedrooms and bathrooms first above it),
//! 0.2 m of slab between a ceiling and the floor above, and a straight
//! flight of stairs from each storey to the next: against an outside wall,
//! 1 m wide, treads of 0.22 m, rises under 0.19 m (Habitat's agent climbs
//! 0.2 m), a clear approach and landing, a railing round the stairwell. The
//! storeys' rooms and objects carry their level; Recast makes them one
//! island. Every invariant above holds on each storey.
//!
//! [`generate_furnished_home`] builds the same kind of home with real models
//! from a [`library::FurnitureLibrary`] in place of the primitive shapes
//! where the library has a model that fits; the scene's
//! [`Scene::credits`] name each model's author and licence.

pub mod floorplan;
mod furniture;
pub mod library;
mod placement;
mod rooms;
mod sampler;
mod shapes;
mod storeys;
pub mod walkable;

use crate::instance::InstanceId;
use alloc::format;
use alloc::string::String;
use alloc::vec::Vec;

use floorplan::{Axis, FloorPlan, PlanParams, Rect};
use furniture::Item;
use library::FurnitureLibrary;
use rand_core::{Rng, SeedableRng};
use sampler::Sampler;
use shapes::{Parts, Quarter, rgb};
use walkable::WalkGrid;

use crate::aabb::Aabb;
use crate::category::{ObjectCategory, RoomCategory};
use crate::error::GeometryError;
use crate::math::{Point3, Vector3};
use crate::mesh::{Rgba, TriMesh};
use crate::obb::Obb;
use crate::scene::{Level, Room, Scene, SceneObject, Support, Surface};

/// Parameters of a procedural home.
#[derive(Clone, Debug, PartialEq)]
pub struct HomeParams {
    /// Number of rooms (of each storey), 3 to 12.
    pub rooms: usize,
    /// Scales every room's side (0.7 to 1.6; 1.0 gives typical room areas).
    pub size_scale: f32,
    /// How much optional furniture and how many small objects, 0 to 1.
    pub clutter: f32,
    /// Floor-to-ceiling height in metres (2.3 to 4).
    pub ceiling_height: f32,
    /// Wall thickness in metres (0.05 to 0.3).
    pub wall_thickness: f32,
    /// Rough door opening width in metres (0.8 to 1.6); the frame takes 5 cm a side.
    pub door_width: f32,
    /// Door opening height in metres.
    pub door_height: f32,
    /// Storeys, 1 to 3 (3 with at most 10 rooms each), each of `rooms`
    /// rooms over the same footprint and joined by straight flights of
    /// stairs (see [the module docs](self)).
    pub storeys: usize,
}

impl Default for HomeParams {
    fn default() -> Self {
        HomeParams {
            rooms: 6,
            size_scale: 1.0,
            clutter: 0.5,
            ceiling_height: 2.7,
            wall_thickness: 0.1,
            door_width: 1.0,
            door_height: 2.1,
            storeys: 1,
        }
    }
}

impl HomeParams {
    /// Checks every parameter's range.
    pub fn validate(&self) -> Result<(), GeometryError> {
        let bad = |m: String| Err(GeometryError::InvalidParams(m));
        let within = |v: f32, lo: f32, hi: f32| v.is_finite() && v >= lo && v <= hi;
        if !(3..=12).contains(&self.rooms) {
            return bad(format!("rooms must be 3 to 12, got {}", self.rooms));
        }
        if !within(self.size_scale, 0.7, 1.6) {
            return bad(format!(
                "size_scale must be 0.7 to 1.6, got {}",
                self.size_scale
            ));
        }
        if !within(self.clutter, 0.0, 1.0) {
            return bad(format!("clutter must be 0 to 1, got {}", self.clutter));
        }
        if !within(self.ceiling_height, 2.3, 4.0) {
            return bad(format!(
                "ceiling_height must be 2.3 to 4 m, got {}",
                self.ceiling_height
            ));
        }
        if !within(self.wall_thickness, 0.05, 0.3) {
            return bad(format!(
                "wall_thickness must be 0.05 to 0.3 m, got {}",
                self.wall_thickness
            ));
        }
        if !within(self.door_width, 0.8, 1.6) {
            return bad(format!(
                "door_width must be 0.8 to 1.6 m, got {}",
                self.door_width
            ));
        }
        if !(1..=3).contains(&self.storeys) {
            return bad(format!("storeys must be 1 to 3, got {}", self.storeys));
        }
        if self.storeys == 3 && self.rooms > 10 {
            // Beyond 30 rooms the flights crowd too many bedrooms to furnish.
            return bad(format!(
                "a home of 3 storeys has at most 10 rooms a storey, got {}",
                self.rooms
            ));
        }
        if !within(self.door_height, 1.9, self.ceiling_height - 0.1) {
            return bad(format!(
                "door_height must be 1.9 m to 10 cm under the ceiling, got {}",
                self.door_height
            ));
        }
        Ok(())
    }
}

/// Generates the home for `seed`, named `home_<seed>`.
///
/// ```
/// use homeseek_geometry::procgen::{generate_home, HomeParams};
/// let a = generate_home(&HomeParams::default(), 11).unwrap();
/// let b = generate_home(&HomeParams::default(), 11).unwrap();
/// assert_eq!(a, b); // deterministic
/// assert_eq!(a.name, "home_000011");
/// ```
pub fn generate_home(params: &HomeParams, seed: u64) -> Result<Scene, GeometryError> {
    generate(params, seed, None)
}

/// Generates the home for `seed` furnished with `library`'s models wherever
/// one fits the piece the room priors drew (see [`library`]); pieces no
/// model fits keep their primitive shape. The home differs from
/// [`generate_home`]'s for the same seed (choosing models draws from the
/// same random stream), and is the same for the same seed and library.
///
/// ```
/// use homeseek_geometry::procgen::library::{FurnitureModel, ModelSet};
/// use homeseek_geometry::procgen::{generate_furnished_home, HomeParams};
/// use homeseek_geometry::{InstanceId, ModelCredit, ObjectCategory, TriMesh, Vector3};
/// // A "sofa" that is an octahedron-ish wedge: any mesh will do.
/// let mut wedge = TriMesh::new();
/// wedge.push_cuboid([0.0, 0.0, 0.0], [2.0, 0.85, 0.9], [90, 60, 140, 255], InstanceId::NONE);
/// let sofa = FurnitureModel {
///     category: ObjectCategory::Sofa,
///     room: None,
///     size: Vector3::new(2.0, 0.85, 0.9),
///     drop_height: Some(0.45),
///     credit: ModelCredit { model: "demo#sofa".into(), name: "Sofa".into(), ..ModelCredit::default() },
/// };
/// let library = ModelSet::new(vec![(sofa, wedge)]).unwrap();
/// let home = generate_furnished_home(&HomeParams::default(), 3, &library).unwrap();
/// let credit = &home.credits[0];
/// assert_eq!(credit.model, "demo#sofa");
/// assert!(credit.instances.iter().all(|&id| home.category_of(id) == Some(ObjectCategory::Sofa)));
/// ```
pub fn generate_furnished_home(
    params: &HomeParams,
    seed: u64,
    library: &dyn FurnitureLibrary,
) -> Result<Scene, GeometryError> {
    generate(params, seed, Some(library))
}

fn generate(
    params: &HomeParams,
    seed: u64,
    library: Option<&dyn FurnitureLibrary>,
) -> Result<Scene, GeometryError> {
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
    let mut scene = build(params, &mut rng, library).map_err(|e| match e {
        GeometryError::GenerationFailed { reason, .. } => {
            GeometryError::GenerationFailed { seed, reason }
        }
        e => e,
    })?;
    scene.name = match library {
        None => format!("home_{seed:06}"),
        Some(_) => format!("home_{seed:06}_furnished"),
    };
    Ok(scene)
}

/// Generates a home drawing randomness from `rng` (named `home`).
pub fn generate_home_with_rng<R: Rng + ?Sized>(
    params: &HomeParams,
    rng: &mut R,
) -> Result<Scene, GeometryError> {
    build(params, rng, None)
}

fn build<R: Rng + ?Sized>(
    params: &HomeParams,
    rng: &mut R,
    library: Option<&dyn FurnitureLibrary>,
) -> Result<Scene, GeometryError> {
    params.validate()?;
    let mut s = Sampler::new(rng);
    if params.storeys > 1 {
        return storeys::build(params, &mut s, library);
    }
    let plan_params = PlanParams {
        rooms: params.rooms,
        size_scale: params.size_scale,
        wall_thickness: params.wall_thickness,
        door_width: params.door_width,
    };
    let mut last = String::from("no floor plan met the room shape limits");
    for _ in 0..16 {
        let Some(plan) = floorplan::plan(&plan_params, &mut s) else {
            continue;
        };
        let mut b = Builder::new(params, &plan, library);
        b.architecture(&plan);
        let furnished = b.furnish_all(&plan, &mut s);
        if let Some(e) = b.failure.take() {
            return Err(e);
        }
        match furnished {
            Ok(()) => return Ok(b.finish()),
            Err(reason) => last = reason,
        }
    }
    Err(GeometryError::GenerationFailed {
        seed: 0,
        reason: last,
    })
}

/// A side of a rectangle: `N` is the minimum-z side, `S` maximum z, `W`
/// minimum x, `E` maximum x.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Side {
    N,
    S,
    W,
    E,
}

impl Side {
    const ALL: [Side; 4] = [Side::N, Side::S, Side::W, Side::E];
    /// The turn that makes an object on this side face across the rectangle.
    fn facing_turn(self) -> Quarter {
        match self {
            Side::N => Quarter(0),
            Side::S => Quarter(2),
            Side::W => Quarter(1),
            Side::E => Quarter(3),
        }
    }
    fn opposite(self) -> Side {
        match self {
            Side::N => Side::S,
            Side::S => Side::N,
            Side::W => Side::E,
            Side::E => Side::W,
        }
    }
}

/// Where an object may go.
#[derive(Clone, Copy)]
enum Mode {
    /// Back against a wall of the room, facing in.
    Wall,
    /// Against a wall at one of its ends (a corner).
    Corner,
    /// Anywhere on the floor.
    Free,
    /// Hung on a wall with its bottom at a height in the range.
    WallMounted(f32, f32),
    /// Beside an object that stands against a wall, on the same wall.
    Beside(Placed),
    /// Next to one of the given sides of an object, facing it.
    Around(Placed, [Option<Side>; 4]),
    /// On a surface of a receptacle, with an optional fixed turn.
    On(Placed, Option<Quarter>),
}

/// What the placement logic remembers of an object.
#[derive(Clone, Copy, Debug)]
struct Placed {
    id: u32,
    aabb: Aabb,
    wall: Option<Side>,
    turn: Quarter,
    index: usize,
}

struct RoomCtx {
    index: usize,
    category: RoomCategory,
    interior: Rect,
    door_zones: Vec<Rect>,
}

const GAP: f32 = 0.01;
/// Obstacles lower than this block walking (Habitat's default agent height).
const AGENT_HEIGHT: f32 = 1.5;
/// Cell size and clearance of the generator's walkability grid. The
/// clearance exceeds ObjectNav's 0.18 m agent radius by more than half a
/// cell, so any other discretisation at that radius agrees on what is
/// connected (a borderline gap accepted here would be closed there).
const GRID_CELL: f32 = 0.1;
const CLEARANCE: f32 = 0.25;
/// The ObjectNav agent radius: at it, floor unreachable from the main piece
/// (pockets behind furniture) must stay under `MAX_POCKET_CELLS`.
const POCKET_CLEARANCE: f32 = 0.18;
const MAX_POCKET_CELLS: usize = 50;
/// Every object keeps walkable floor within this distance: ObjectNav's 1 m
/// view-point radius, less a cell of margin for discretisation.
const REACH: f32 = 0.9;

struct Builder<'p> {
    params: &'p HomeParams,
    mesh: TriMesh,
    objects: Vec<SceneObject>,
    placed: Vec<Placed>,
    rooms: Vec<Room>,
    grid: WalkGrid,
    pockets: WalkGrid,
    wall_color: Rgba,
    library: Option<&'p dyn FurnitureLibrary>,
    /// Each library model placed: (model index, instance id).
    used: Vec<(usize, u32)>,
    /// A library model that could not be loaded: generation stops with it.
    failure: Option<GeometryError>,
    /// Thickness of the floor slabs under `y = 0`.
    slab: f32,
    /// Openings in a room's floor (a stairwell from below), by room index.
    floor_holes: Vec<(usize, Rect)>,
    /// Openings in a room's ceiling (the stairwell above its stairs).
    ceiling_holes: Vec<(usize, Rect)>,
    /// Floor no furniture may stand on (stairs, their approach and landing).
    keep_clear: Vec<(usize, Rect)>,
}

struct Snapshot {
    vertices: usize,
    triangles: usize,
    objects: usize,
    placed: usize,
    used: usize,
    grid: WalkGrid,
    pockets: WalkGrid,
}

impl<'p> Builder<'p> {
    fn new(
        params: &'p HomeParams,
        plan: &FloorPlan,
        library: Option<&'p dyn FurnitureLibrary>,
    ) -> Self {
        let bounds = plan.bounds();
        let mut grid = WalkGrid::new(bounds, GRID_CELL, CLEARANCE);
        let mut pockets = WalkGrid::new(bounds, GRID_CELL, POCKET_CLEARANCE);
        for (_, r) in &plan.rooms {
            grid.add_floor(r);
            pockets.add_floor(r);
        }
        Builder {
            params,
            mesh: TriMesh::new(),
            objects: Vec::new(),
            placed: Vec::new(),
            rooms: Vec::new(),
            grid,
            pockets,
            wall_color: rgb(236, 232, 222),
            library,
            used: Vec::new(),
            failure: None,
            slab: 0.05,
            floor_holes: Vec::new(),
            ceiling_holes: Vec::new(),
            keep_clear: Vec::new(),
        }
    }

    fn next_id(&self) -> u32 {
        self.objects.len() as u32 + 1
    }

    /// Adds an object's mesh (already in world space) and its semantics.
    #[allow(clippy::too_many_arguments)]
    fn add_object(
        &mut self,
        mesh: TriMesh,
        category: ObjectCategory,
        obb: Obb,
        room: Option<u32>,
        support: Support,
        pickable: bool,
        surfaces: Vec<Surface>,
    ) -> u32 {
        let id = self.next_id();
        let first = self.mesh.num_triangles();
        let mut mesh = mesh;
        mesh.triangle_instances.fill(InstanceId(id));
        self.mesh.append(&mesh);
        let triangles = first..self.mesh.num_triangles();
        let aabb = self.mesh.triangles_aabb(triangles.clone());
        let receptacle = !surfaces.is_empty();
        self.objects.push(SceneObject {
            instance_id: InstanceId(id),
            category,
            aabb,
            obb,
            room,
            level: 0,
            pickable,
            receptacle,
            support,
            surfaces,
            triangles,
        });
        id
    }

    fn slab(
        &mut self,
        min: [f32; 3],
        max: [f32; 3],
        color: Rgba,
        category: ObjectCategory,
        room: Option<u32>,
    ) -> u32 {
        let mut p = Parts::new();
        p.cuboid(min, max, color);
        let aabb = Aabb::new(Point3::from(min), Point3::from(max));
        self.add_object(
            p.mesh,
            category,
            Obb::from_aabb(&aabb),
            room,
            Support::Unknown,
            false,
            Vec::new(),
        )
    }

    fn architecture(&mut self, plan: &FloorPlan) {
        let h = self.params.ceiling_height;
        let t = self.params.wall_thickness;
        for (i, (cat, r)) in plan.rooms.iter().enumerate() {
            self.rooms.push(Room {
                id: i as u32,
                category: *cat,
                level: 0,
                aabb: Aabb::new(Point3::new(r.x0, 0.0, r.z0), Point3::new(r.x1, h, r.z1)),
            });
            let floor = match cat {
                RoomCategory::Bathroom => rgb(200, 205, 210),
                RoomCategory::Kitchen => rgb(185, 175, 160),
                RoomCategory::Bedroom => rgb(165, 140, 125),
                _ => rgb(176, 130, 88),
            };
            let holes = |list: &[(usize, Rect)]| -> Vec<Rect> {
                list.iter()
                    .filter(|(room, _)| *room == i)
                    .map(|(_, h)| *h)
                    .collect()
            };
            let mut p = Parts::new();
            for piece in storeys::cut(r, &holes(&self.floor_holes)) {
                p.cuboid(
                    [piece.x0, -self.slab, piece.z0],
                    [piece.x1, 0.0, piece.z1],
                    floor,
                );
            }
            let aabb = Aabb::new(
                Point3::new(r.x0, -self.slab, r.z0),
                Point3::new(r.x1, 0.0, r.z1),
            );
            self.add_object(
                p.mesh,
                ObjectCategory::Floor,
                Obb::from_aabb(&aabb),
                Some(i as u32),
                Support::Unknown,
                false,
                Vec::new(),
            );
            // The ceiling is a single surface facing down, as in scanned
            // homes: a slab's top would be a walkable roof to Recast.
            let mut p = Parts::new();
            for piece in storeys::cut(r, &holes(&self.ceiling_holes)) {
                p.ceiling(
                    [piece.x0, h, piece.z0],
                    [piece.x1, h, piece.z1],
                    rgb(250, 250, 248),
                );
            }
            let aabb = Aabb::new(Point3::new(r.x0, h, r.z0), Point3::new(r.x1, h, r.z1));
            let obb = Obb::from_aabb(&aabb);
            self.add_object(
                p.mesh,
                ObjectCategory::Ceiling,
                obb,
                Some(i as u32),
                Support::Unknown,
                false,
                Vec::new(),
            );
        }
        let wall = self.wall_color;
        for wp in &plan.walls {
            let lo = if wp.closed_lo { wp.lo - t * 0.5 } else { wp.lo };
            let hi = if wp.closed_hi { wp.hi + t * 0.5 } else { wp.hi };
            if hi - lo < 1e-4 {
                continue;
            }
            let (min, max) = along(wp.axis, wp.at, t, lo, hi, 0.0, h);
            self.slab(min, max, wall, ObjectCategory::Wall, None);
            self.stamp(
                &Rect {
                    x0: min[0],
                    z0: min[2],
                    x1: max[0],
                    z1: max[2],
                },
                1,
            );
        }
        let dh = self.params.door_height;
        for d in &plan.doors {
            let (min, max) = along(d.axis, d.at, t, d.lo(), d.hi(), dh, h);
            self.slab(min, max, wall, ObjectCategory::Wall, None);
            // The frame: two jambs and a head, inside the wall's thickness.
            let frame = rgb(245, 245, 245);
            let mut p = Parts::new();
            let j = 0.05;
            for (lo, hi) in [(d.lo(), d.lo() + j), (d.hi() - j, d.hi())] {
                let (min, max) = along(d.axis, d.at, t, lo, hi, 0.0, dh);
                p.cuboid(min, max, frame);
            }
            let (min, max) = along(d.axis, d.at, t, d.lo() + j, d.hi() - j, dh - j, dh);
            p.cuboid(min, max, frame);
            let (min, max) = along(d.axis, d.at, t, d.lo(), d.hi(), 0.0, dh);
            let aabb = Aabb::new(Point3::from(min), Point3::from(max));
            self.add_object(
                p.mesh,
                ObjectCategory::Door,
                Obb::from_aabb(&aabb),
                None,
                Support::Unknown,
                false,
                Vec::new(),
            );
            for (lo, hi) in [(d.lo(), d.lo() + j), (d.hi() - j, d.hi())] {
                let (min, max) = along(d.axis, d.at, t, lo, hi, 0.0, dh);
                self.stamp(
                    &Rect {
                        x0: min[0],
                        z0: min[2],
                        x1: max[0],
                        z1: max[2],
                    },
                    1,
                );
            }
        }
    }

    /// Adds or removes an obstacle footprint on both walkability grids.
    fn stamp(&mut self, r: &Rect, delta: i32) {
        self.grid.stamp(r, delta);
        self.pockets.stamp(r, delta);
    }

    fn snapshot(&self) -> Snapshot {
        Snapshot {
            vertices: self.mesh.num_vertices(),
            triangles: self.mesh.num_triangles(),
            objects: self.objects.len(),
            placed: self.placed.len(),
            used: self.used.len(),
            grid: self.grid.clone(),
            pockets: self.pockets.clone(),
        }
    }

    fn restore(&mut self, s: Snapshot) {
        self.mesh.truncate(s.vertices, s.triangles);
        self.objects.truncate(s.objects);
        self.placed.truncate(s.placed);
        self.used.truncate(s.used);
        self.grid = s.grid;
        self.pockets = s.pockets;
    }

    fn furnish_all<R: Rng + ?Sized>(
        &mut self,
        plan: &FloorPlan,
        s: &mut Sampler<'_, R>,
    ) -> Result<(), String> {
        let t = self.params.wall_thickness;
        for (i, (cat, r)) in plan.rooms.iter().enumerate() {
            let interior = r.shrunk(t * 0.5);
            let door_zones = plan
                .doors
                .iter()
                .filter(|d| d.rooms.contains(&i))
                .map(|d| door_zone(d, t))
                .chain(
                    self.keep_clear
                        .iter()
                        .filter(|(room, _)| *room == i)
                        .map(|(_, r)| *r),
                )
                .collect();
            let ctx = RoomCtx {
                index: i,
                category: *cat,
                interior,
                door_zones,
            };
            let mut ok = false;
            for _ in 0..10 {
                let snap = self.snapshot();
                if self.furnish_room(&ctx, s) {
                    ok = true;
                    break;
                }
                self.restore(snap);
            }
            if !ok {
                return Err(format!(
                    "could not furnish the {} ({:.1} m²)",
                    cat,
                    r.area()
                ));
            }
        }
        Ok(())
    }

    fn finish(self) -> Scene {
        let mut credits: Vec<crate::scene::ModelCredit> = Vec::new();
        if let Some(library) = self.library {
            let mut used = self.used;
            used.sort_unstable();
            let mut last_model = None;
            for (model, id) in used {
                if last_model != Some(model) {
                    last_model = Some(model);
                    credits.push(crate::scene::ModelCredit {
                        instances: Vec::new(),
                        ..library.models()[model].credit.clone()
                    });
                }
                let last = credits.len() - 1;
                credits[last].instances.push(InstanceId(id));
            }
        }
        Scene {
            credits,
            name: String::from("home"),
            mesh: self.mesh,
            levels: alloc::vec![Level {
                index: 0,
                floor_y: 0.0,
                ceiling_y: self.params.ceiling_height
            }],
            rooms: self.rooms,
            objects: self.objects,
        }
    }
}

/// The floor in front of a door on both sides that furniture keeps clear.
fn door_zone(d: &floorplan::Door, t: f32) -> Rect {
    let (lo, hi) = (d.lo() - 0.1, d.hi() + 0.1);
    let (a, b) = (d.at - t * 0.5 - 0.9, d.at + t * 0.5 + 0.9);
    match d.axis {
        Axis::X => Rect {
            x0: a,
            z0: lo,
            x1: b,
            z1: hi,
        },
        Axis::Z => Rect {
            x0: lo,
            z0: a,
            x1: hi,
            z1: b,
        },
    }
}

fn rect_of(a: &Aabb) -> Rect {
    Rect {
        x0: a.min.x,
        z0: a.min.z,
        x1: a.max.x,
        z1: a.max.z,
    }
}

/// The box of a wall-line piece: thickness `t` across the line at `at`,
/// `[lo, hi]` along it and `[y0, y1]` in height.
fn along(axis: Axis, at: f32, t: f32, lo: f32, hi: f32, y0: f32, y1: f32) -> ([f32; 3], [f32; 3]) {
    match axis {
        Axis::X => ([at - t * 0.5, y0, lo], [at + t * 0.5, y1, hi]),
        Axis::Z => ([lo, y0, at - t * 0.5], [hi, y1, at + t * 0.5]),
    }
}
