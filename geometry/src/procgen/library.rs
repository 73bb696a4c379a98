//! Furniture libraries: real models the generator may place instead of its
//! own primitive shapes.
//!
//! The room priors still decide what goes where and how large it is; a
//! library only changes what a piece looks like. When the generator has
//! drawn, say, a 1.6 × 2.1 × 1.0 m bed, it asks the library for the beds
//! whose own size is close to that (no axis scaled by more than
//! [`MAX_SCALE`], no two axes by more than [`MAX_STRETCH`] against each
//! other), picks one with the home's random stream, and fits its mesh to the
//! drawn box. The box is the one every placement check ran on, so a
//! furnished home keeps every invariant of the plain one: no intersections,
//! one connected walkable floor, free floor within reach of every object.
//! A receptacle's surfaces move to the height the model gives for objects
//! dropped on it.
//!
//! [`ModelSet`] is a library held in memory; `formats::sweethome3d` (with
//! `std`) reads Sweet Home 3D's furniture catalogues.

use alloc::sync::Arc;
use alloc::vec::Vec;

use crate::category::{ObjectCategory, RoomCategory};
use crate::error::GeometryError;
use crate::math::Vector3;
use crate::mesh::TriMesh;
use crate::scene::ModelCredit;

/// The most a model is scaled along any axis to fit a drawn box (and the
/// least is its inverse).
pub const MAX_SCALE: f32 = 1.6;
/// The most one axis is scaled against another, so shapes keep their
/// proportions.
pub const MAX_STRETCH: f32 = 1.5;

/// One model a library offers.
#[derive(Clone, Debug, PartialEq)]
pub struct FurnitureModel {
    /// What it is.
    pub category: ObjectCategory,
    /// The room kind its catalogue files it under, when it names one; the
    /// generator prefers models filed under the room being furnished.
    pub room: Option<RoomCategory>,
    /// Width (x), height (y) and depth (z) in metres, front toward +Z.
    pub size: Vector3,
    /// Height above its bottom, in metres, at which objects put on it rest
    /// (a bed's mattress, a sofa's seat); `None`: its top.
    pub drop_height: Option<f32>,
    /// Who made it and under which licence (`instances` empty).
    pub credit: ModelCredit,
}

impl FurnitureModel {
    /// The per-axis scale that fits the model to a `w × h × d` box, if the
    /// model is close enough to that box's size and shape.
    ///
    /// ```
    /// use homeseek_geometry::procgen::library::FurnitureModel;
    /// use homeseek_geometry::{ModelCredit, ObjectCategory, Vector3};
    /// let bed = FurnitureModel {
    ///     category: ObjectCategory::Bed,
    ///     room: None,
    ///     size: Vector3::new(1.4, 1.0, 2.0),
    ///     drop_height: Some(0.6),
    ///     credit: ModelCredit::default(),
    /// };
    /// assert!(bed.fit(1.6, 1.0, 2.1).is_some());
    /// assert!(bed.fit(1.0, 1.0, 2.0).is_some()); // a single bed: 0.71x as wide
    /// assert!(bed.fit(0.5, 0.5, 2.0).is_none()); // a bench is not a bed
    /// ```
    pub fn fit(&self, w: f32, h: f32, d: f32) -> Option<Vector3> {
        let s = Vector3::new(w / self.size.x, h / self.size.y, d / self.size.z);
        let (lo, hi) = (s.min(), s.max());
        let ok = s.iter().all(|v| v.is_finite())
            && lo >= 1.0 / MAX_SCALE
            && hi <= MAX_SCALE
            && hi <= lo * MAX_STRETCH;
        ok.then_some(s)
    }
}

/// Where the generator finds real models.
///
/// Implementations load meshes on demand and may cache them; a library
/// shared by threads that build homes in parallel must also be `Sync`.
pub trait FurnitureLibrary {
    /// Every model offered, indexed as [`FurnitureLibrary::mesh`] expects.
    fn models(&self) -> &[FurnitureModel];

    /// Model `index`'s mesh in its local frame: centred on the origin in x
    /// and z, bottom at `y = 0`, front toward +Z, extents equal to its
    /// [`FurnitureModel::size`]. Its triangles carry no instance.
    fn mesh(&self, index: usize) -> Result<Arc<TriMesh>, GeometryError>;

    /// The share (0 to 1) of model `index`'s triangles that are textured.
    /// By default its mesh is loaded; a library that keeps the meshes it
    /// loads may count without keeping this one.
    fn textured_share(&self, index: usize) -> Result<f32, GeometryError> {
        Ok(textured_share(&*self.mesh(index)?))
    }
}

/// The share (0 to 1) of `mesh`'s triangles that are textured; 0 for a
/// mesh without triangles.
///
/// ```
/// use homeseek_geometry::procgen::library::textured_share;
/// use homeseek_geometry::{InstanceId, TriMesh};
/// let mut m = TriMesh::new();
/// m.push_cuboid([0.0; 3], [1.0; 3], [200, 30, 30, 255], InstanceId::NONE);
/// assert_eq!(textured_share(&m), 0.0);
/// ```
pub fn textured_share(mesh: &TriMesh) -> f32 {
    let n = mesh.num_triangles();
    if n == 0 {
        return 0.0;
    }
    let textured = (0..n).filter(|&t| mesh.material_of(t).is_some()).count();
    textured as f32 / n as f32
}

/// A library held in memory.
///
/// ```
/// use homeseek_geometry::procgen::library::{FurnitureLibrary, FurnitureModel, ModelSet};
/// use homeseek_geometry::{InstanceId, ModelCredit, ObjectCategory, TriMesh, Vector3};
/// let mut cube = TriMesh::new();
/// cube.push_cuboid([-0.25, 0.0, -0.25], [0.25, 0.9, 0.25], [200, 30, 30, 255], InstanceId::NONE);
/// let chair = FurnitureModel {
///     category: ObjectCategory::Chair,
///     room: None,
///     size: Vector3::new(0.5, 0.9, 0.5),
///     drop_height: None,
///     credit: ModelCredit { name: "Red chair".into(), ..ModelCredit::default() },
/// };
/// let set = ModelSet::new(vec![(chair, cube)]).unwrap();
/// assert_eq!(set.models().len(), 1);
/// assert_eq!(set.mesh(0).unwrap().num_triangles(), 12);
/// ```
#[derive(Clone, Debug, Default)]
pub struct ModelSet {
    models: Vec<FurnitureModel>,
    meshes: Vec<Arc<TriMesh>>,
}

impl ModelSet {
    /// A library of these models; each mesh is moved into the model's local
    /// frame and scaled to its size.
    pub fn new(models: Vec<(FurnitureModel, TriMesh)>) -> Result<Self, GeometryError> {
        let mut set = ModelSet::default();
        for (model, mesh) in models {
            let mesh =
                fit_to_size(mesh, model.size).map_err(|problem| GeometryError::FurnitureModel {
                    model: model.credit.model.clone(),
                    problem,
                })?;
            set.models.push(model);
            set.meshes.push(Arc::new(mesh));
        }
        Ok(set)
    }
}

impl FurnitureLibrary for ModelSet {
    fn models(&self) -> &[FurnitureModel] {
        &self.models
    }

    fn mesh(&self, index: usize) -> Result<Arc<TriMesh>, GeometryError> {
        self.meshes
            .get(index)
            .cloned()
            .ok_or_else(|| GeometryError::FurnitureModel {
                model: alloc::format!("#{index}"),
                problem: alloc::format!("the library has {} models", self.models.len()),
            })
    }
}

/// The share of a model's triangles that "mostly textured" means: half.
pub const MOSTLY_TEXTURED: f32 = 0.5;

/// The models of another library whose surfaces are mostly textured: the
/// look of a scanned home, where every surface is a photograph, rather
/// than of a catalogue's flat material colours. The generator gives the
/// pieces no such model fits their primitive shapes, as with any library.
///
/// Choosing needs each model's textured share
/// ([`FurnitureLibrary::textured_share`]), so [`TexturedModels::new`]
/// loads every model once.
///
/// ```
/// use homeseek_geometry::procgen::library::{FurnitureLibrary, FurnitureModel, ModelSet, TexturedModels};
/// use homeseek_geometry::texture::{Material, Texture};
/// use homeseek_geometry::{InstanceId, ModelCredit, ObjectCategory, TriMesh, Vector3};
/// use std::sync::Arc;
/// let model = |name: &str| FurnitureModel {
///     category: ObjectCategory::Chair,
///     room: None,
///     size: Vector3::new(0.5, 0.9, 0.5),
///     drop_height: None,
///     credit: ModelCredit { name: name.into(), ..ModelCredit::default() },
/// };
/// let mut plain = TriMesh::new();
/// plain.push_cuboid([0.0; 3], [0.5, 0.9, 0.5], [200, 30, 30, 255], InstanceId::NONE);
/// let mut wood = plain.clone();
/// let texture = Arc::new(Texture::from_rgba8(1, 1, vec![[150, 100, 60, 255]]).unwrap());
/// let id = wood.push_material(Material::new(texture));
/// wood.triangle_materials = vec![id; wood.num_triangles()];
/// let set = ModelSet::new(vec![(model("plain"), plain), (model("wood"), wood)]).unwrap();
/// let textured = TexturedModels::new(set, 0.5).unwrap();
/// assert_eq!(textured.models().len(), 1);
/// assert_eq!(textured.models()[0].credit.name, "wood");
/// assert_eq!(textured.mesh(0).unwrap().num_triangles(), 12);
/// assert_eq!(textured.inner().models().len(), 2);
/// assert!(TexturedModels::new(textured.inner().clone(), f32::NAN).is_err());
/// ```
#[derive(Clone, Debug)]
pub struct TexturedModels<L> {
    inner: L,
    /// The inner library's index of each model kept.
    kept: Vec<usize>,
    models: Vec<FurnitureModel>,
}

impl<L: FurnitureLibrary> TexturedModels<L> {
    /// Keeps the models of `inner` of whose triangles at least
    /// `min_share` (0 to 1) are textured; an error names a model that
    /// cannot be loaded, or a share out of range.
    pub fn new(inner: L, min_share: f32) -> Result<Self, GeometryError> {
        if !(0.0..=1.0).contains(&min_share) {
            return Err(GeometryError::FurnitureModel {
                model: "textured models".into(),
                problem: alloc::format!("the textured share must be 0 to 1, got {min_share}"),
            });
        }
        let mut kept = Vec::new();
        for i in 0..inner.models().len() {
            let share = inner.textured_share(i)?;
            if share > 0.0 && share >= min_share {
                kept.push(i);
            }
        }
        let models = kept.iter().map(|&i| inner.models()[i].clone()).collect();
        Ok(TexturedModels {
            inner,
            kept,
            models,
        })
    }

    /// The library the models were chosen from.
    pub fn inner(&self) -> &L {
        &self.inner
    }
}

impl<L: FurnitureLibrary> FurnitureLibrary for TexturedModels<L> {
    fn models(&self) -> &[FurnitureModel] {
        &self.models
    }

    fn mesh(&self, index: usize) -> Result<Arc<TriMesh>, GeometryError> {
        match self.kept.get(index) {
            Some(&i) => self.inner.mesh(i),
            None => Err(GeometryError::FurnitureModel {
                model: alloc::format!("#{index}"),
                problem: alloc::format!("the library has {} models", self.models.len()),
            }),
        }
    }
}

/// Moves a mesh into the local frame (centred in x and z, bottom at 0) and
/// scales it to `size`; an error says why it cannot be.
pub fn fit_to_size(mut mesh: TriMesh, size: Vector3) -> Result<TriMesh, alloc::string::String> {
    if mesh.num_triangles() == 0 {
        return Err("it has no triangles".into());
    }
    if !(size.iter().all(|v| v.is_finite() && *v > 0.0)) {
        return Err(alloc::format!(
            "its size {} x {} x {} m is not positive and finite",
            size.x,
            size.y,
            size.z
        ));
    }
    let b = mesh.aabb();
    let e = b.extents();
    if !(e.iter().all(|v| v.is_finite() && *v > 1e-6)) {
        return Err("its vertices are flat or not finite".into());
    }
    let c = b.center();
    let s = size.component_div(&e);
    for p in &mut mesh.positions {
        p.x = (p.x - c.x) * s.x;
        p.y = (p.y - b.min.y) * s.y;
        p.z = (p.z - c.z) * s.z;
    }
    mesh.validate().map_err(|e| alloc::format!("{e}"))?;
    Ok(mesh)
}
