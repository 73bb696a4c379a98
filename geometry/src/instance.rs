//! Semantic instance ids: which object a triangle, pixel or body belongs to.

use core::fmt;

/// The id of one object instance in a scene: the semantic sensor's pixel
/// value, the label of its triangles, its physics body. `InstanceId::NONE`
/// (0, as in Habitat's semantic sensor) labels geometry that belongs to no
/// object (walls, floors, unlabelled architecture).
///
/// Files carry it as a plain number (`"instance_id": 7`).
///
/// ```
/// use homeseek_geometry::InstanceId;
///
/// let chair = InstanceId::new(7);
/// assert!(chair.is_some() && InstanceId::NONE.is_none());
/// assert_eq!(chair.get(), 7);
/// assert_eq!(chair.to_string(), "7");
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[cfg_attr(feature = "std", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "std", serde(transparent))]
#[repr(transparent)]
pub struct InstanceId(pub u32);

impl InstanceId {
    /// No object: unlabelled geometry, an empty pixel.
    pub const NONE: InstanceId = InstanceId(0);

    /// The instance with this number.
    pub const fn new(id: u32) -> InstanceId {
        InstanceId(id)
    }

    /// Its number (the semantic sensor's pixel value).
    pub const fn get(self) -> u32 {
        self.0
    }

    /// Whether this is [`InstanceId::NONE`].
    pub const fn is_none(self) -> bool {
        self.0 == 0
    }

    /// Whether this names an object.
    pub const fn is_some(self) -> bool {
        self.0 != 0
    }
}

impl fmt::Display for InstanceId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.0.fmt(f)
    }
}

impl From<u32> for InstanceId {
    fn from(id: u32) -> InstanceId {
        InstanceId(id)
    }
}

impl From<InstanceId> for u32 {
    fn from(id: InstanceId) -> u32 {
        id.0
    }
}
