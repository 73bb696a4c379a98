//! Typed semantic categories: objects (mpcat40 and homeseek's small
//! pickables), rooms, and the ObjectNav category maps of MP3D, HM3D and
//! Gibson.
//!
//! The MP3D table is exactly `category_to_task_category_id` and
//! `category_to_mp3d_category_id` of Habitat's MP3D ObjectNav dataset
//! (`shared/reference/habitat.md` §3.3); HM3D and Gibson likewise.

use crate::error::GeometryError;
use alloc::string::ToString;

macro_rules! object_categories {
    ($( $(#[$doc:meta])* $variant:ident = $name:literal, $mpcat:literal; )*) => {
        /// The category of a semantic object.
        ///
        /// Every variant has a canonical snake_case name (as in Habitat's
        /// datasets) and an mpcat40 index. The first block is mpcat40 itself;
        /// the small pickable objects homeseek adds for Pick-and-Place map to
        /// mpcat40 `objects` (39).
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub enum ObjectCategory {
            $( $(#[$doc])* $variant, )*
        }

        impl ObjectCategory {
            /// Every category, in declaration order.
            pub const ALL: &'static [ObjectCategory] = &[$(ObjectCategory::$variant),*];

            /// The canonical name, as written in files (`"tv_monitor"`).
            pub const fn name(self) -> &'static str {
                match self { $(ObjectCategory::$variant => $name,)* }
            }

            /// The mpcat40 index (Matterport3D's 40-class label set).
            pub const fn mpcat40_index(self) -> u32 {
                match self { $(ObjectCategory::$variant => $mpcat,)* }
            }
        }
    };
}

object_categories! {
    /// mpcat40 0.
    Void = "void", 0;
    /// Walls.
    Wall = "wall", 1;
    /// Floors.
    Floor = "floor", 2;
    /// Chairs.
    Chair = "chair", 3;
    /// Doors and door frames.
    Door = "door", 4;
    /// Tables, desks, coffee tables.
    Table = "table", 5;
    /// Pictures and paintings.
    Picture = "picture", 6;
    /// Cabinets, wardrobes, sideboards, TV stands.
    Cabinet = "cabinet", 7;
    /// Cushions and pillows.
    Cushion = "cushion", 8;
    /// Windows.
    Window = "window", 9;
    /// Sofas.
    Sofa = "sofa", 10;
    /// Beds.
    Bed = "bed", 11;
    /// Curtains.
    Curtain = "curtain", 12;
    /// Chests of drawers, dressers.
    ChestOfDrawers = "chest_of_drawers", 13;
    /// Potted plants.
    Plant = "plant", 14;
    /// Sinks and vanities.
    Sink = "sink", 15;
    /// Stairs.
    Stairs = "stairs", 16;
    /// Ceilings.
    Ceiling = "ceiling", 17;
    /// Toilets.
    Toilet = "toilet", 18;
    /// Stools.
    Stool = "stool", 19;
    /// Towels.
    Towel = "towel", 20;
    /// Mirrors.
    Mirror = "mirror", 21;
    /// Televisions and monitors.
    TvMonitor = "tv_monitor", 22;
    /// Showers.
    Shower = "shower", 23;
    /// Columns.
    Column = "column", 24;
    /// Bathtubs.
    Bathtub = "bathtub", 25;
    /// Kitchen counters.
    Counter = "counter", 26;
    /// Fireplaces.
    Fireplace = "fireplace", 27;
    /// Lamps and lights.
    Lighting = "lighting", 28;
    /// Beams.
    Beam = "beam", 29;
    /// Railings.
    Railing = "railing", 30;
    /// Shelves.
    Shelving = "shelving", 31;
    /// Blinds.
    Blinds = "blinds", 32;
    /// Exercise machines and benches.
    GymEquipment = "gym_equipment", 33;
    /// Armchairs, benches and other seating that is not a chair or sofa.
    Seating = "seating", 34;
    /// Boards and panels.
    BoardPanel = "board_panel", 35;
    /// Other furniture.
    Furniture = "furniture", 36;
    /// Appliances.
    Appliances = "appliances", 37;
    /// Clothes.
    Clothes = "clothes", 38;
    /// Generic small objects.
    Objects = "objects", 39;
    /// Miscellaneous.
    Misc = "misc", 40;
    /// Unlabeled geometry.
    Unlabeled = "unlabeled", 41;
    /// A mug (pickable).
    Mug = "mug", 39;
    /// A bowl (pickable).
    Bowl = "bowl", 39;
    /// A drink can (pickable).
    Can = "can", 39;
    /// A bottle (pickable).
    Bottle = "bottle", 39;
    /// A book (pickable).
    Book = "book", 39;
    /// A toy (pickable).
    Toy = "toy", 39;
    /// A small box (pickable).
    Box = "box", 39;
    /// A vase (pickable).
    Vase = "vase", 39;
}

impl ObjectCategory {
    /// Parses a canonical name; also accepts spaces for underscores and any case.
    ///
    /// ```
    /// use homeseek_geometry::ObjectCategory;
    /// assert_eq!(ObjectCategory::from_name("TV monitor").unwrap(), ObjectCategory::TvMonitor);
    /// assert!(ObjectCategory::from_name("spaceship").is_err());
    /// ```
    pub fn from_name(name: &str) -> Result<Self, GeometryError> {
        let norm = |s: &str| {
            s.chars()
                .map(|c| {
                    if c == ' ' || c == '-' {
                        '_'
                    } else {
                        c.to_ascii_lowercase()
                    }
                })
                .collect::<alloc::string::String>()
        };
        let n = norm(name);
        ObjectCategory::ALL
            .iter()
            .copied()
            .find(|c| c.name() == n)
            .ok_or_else(|| GeometryError::UnknownCategory {
                kind: "object",
                name: name.to_string(),
            })
    }

    /// The mpcat40 category with index `index` (0 `void` to 41
    /// `unlabeled`), as Matterport3D's `.house` files and Habitat name them.
    ///
    /// ```
    /// use homeseek_geometry::ObjectCategory;
    /// assert_eq!(ObjectCategory::from_mpcat40_index(3), Some(ObjectCategory::Chair));
    /// assert_eq!(ObjectCategory::from_mpcat40_index(42), None);
    /// ```
    pub fn from_mpcat40_index(index: u32) -> Option<Self> {
        // The first 42 categories are mpcat40 itself, in index order.
        ObjectCategory::ALL
            .get(index as usize)
            .copied()
            .filter(|c| c.mpcat40_index() == index)
    }

    /// Architecture rather than an object: walls, floors, ceilings, doors,
    /// windows, stairs, columns, beams, railings.
    pub const fn is_architecture(self) -> bool {
        matches!(
            self,
            ObjectCategory::Wall
                | ObjectCategory::Floor
                | ObjectCategory::Ceiling
                | ObjectCategory::Door
                | ObjectCategory::Window
                | ObjectCategory::Stairs
                | ObjectCategory::Column
                | ObjectCategory::Beam
                | ObjectCategory::Railing
        )
    }

    /// The MP3D ObjectNav task id (0..21), if this is one of the 21 goal categories.
    pub fn objectnav_task_id(self) -> Option<u32> {
        MP3D_OBJECTNAV.task_id(self)
    }
}

impl core::fmt::Display for ObjectCategory {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.name())
    }
}

/// The kind of a room (a region of a level).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum RoomCategory {
    /// A bedroom.
    Bedroom,
    /// A bathroom.
    Bathroom,
    /// A kitchen.
    Kitchen,
    /// A living room.
    LivingRoom,
    /// A dining room.
    DiningRoom,
    /// A hallway or corridor.
    Hallway,
    /// An office or study.
    Office,
    /// A laundry or utility room.
    LaundryRoom,
    /// A closet.
    Closet,
    /// A staircase region.
    Stairwell,
    /// Anything else.
    Other,
}

impl RoomCategory {
    /// Every room category.
    pub const ALL: &'static [RoomCategory] = &[
        RoomCategory::Bedroom,
        RoomCategory::Bathroom,
        RoomCategory::Kitchen,
        RoomCategory::LivingRoom,
        RoomCategory::DiningRoom,
        RoomCategory::Hallway,
        RoomCategory::Office,
        RoomCategory::LaundryRoom,
        RoomCategory::Closet,
        RoomCategory::Stairwell,
        RoomCategory::Other,
    ];

    /// The canonical snake_case name.
    pub const fn name(self) -> &'static str {
        match self {
            RoomCategory::Bedroom => "bedroom",
            RoomCategory::Bathroom => "bathroom",
            RoomCategory::Kitchen => "kitchen",
            RoomCategory::LivingRoom => "living_room",
            RoomCategory::DiningRoom => "dining_room",
            RoomCategory::Hallway => "hallway",
            RoomCategory::Office => "office",
            RoomCategory::LaundryRoom => "laundry_room",
            RoomCategory::Closet => "closet",
            RoomCategory::Stairwell => "stairwell",
            RoomCategory::Other => "other",
        }
    }

    /// Parses a name (`"living room"` and `"living_room"` both work).
    pub fn from_name(name: &str) -> Result<Self, GeometryError> {
        let n: alloc::string::String = name
            .chars()
            .map(|c| {
                if c == ' ' || c == '-' {
                    '_'
                } else {
                    c.to_ascii_lowercase()
                }
            })
            .collect();
        RoomCategory::ALL
            .iter()
            .copied()
            .find(|c| c.name() == n)
            .ok_or_else(|| GeometryError::UnknownCategory {
                kind: "room",
                name: name.to_string(),
            })
    }
}

impl core::fmt::Display for RoomCategory {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.name())
    }
}

/// One ObjectNav dataset's goal categories: the name the dataset files use,
/// homeseek's category, and the task id the `objectgoal` sensor reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CategoryMap {
    /// The dataset family (`"mp3d"`, `"hm3d"`, `"gibson"`).
    pub dataset: &'static str,
    /// `(name in the dataset, category, task id)`, ordered by task id.
    pub entries: &'static [(&'static str, ObjectCategory, u32)],
}

impl CategoryMap {
    /// The task id of a category, if it is a goal in this dataset.
    pub fn task_id(&self, c: ObjectCategory) -> Option<u32> {
        self.entries.iter().find(|e| e.1 == c).map(|e| e.2)
    }

    /// The category with this task id.
    pub fn category(&self, task_id: u32) -> Option<ObjectCategory> {
        self.entries.iter().find(|e| e.2 == task_id).map(|e| e.1)
    }

    /// The category the dataset calls `name` (Gibson says `"couch"` for sofa).
    pub fn category_by_dataset_name(&self, name: &str) -> Option<ObjectCategory> {
        self.entries.iter().find(|e| e.0 == name).map(|e| e.1)
    }

    /// The name the dataset uses for a category.
    pub fn dataset_name(&self, c: ObjectCategory) -> Option<&'static str> {
        self.entries.iter().find(|e| e.1 == c).map(|e| e.0)
    }

    /// The goal categories, by task id.
    pub fn categories(&self) -> impl Iterator<Item = ObjectCategory> + '_ {
        self.entries.iter().map(|e| e.1)
    }
}

use ObjectCategory as C;

/// MP3D ObjectNav (2020/2021 challenges): 21 categories. The mpcat40 index of
/// each is [`ObjectCategory::mpcat40_index`].
pub const MP3D_OBJECTNAV: CategoryMap = CategoryMap {
    dataset: "mp3d",
    entries: &[
        ("chair", C::Chair, 0),
        ("table", C::Table, 1),
        ("picture", C::Picture, 2),
        ("cabinet", C::Cabinet, 3),
        ("cushion", C::Cushion, 4),
        ("sofa", C::Sofa, 5),
        ("bed", C::Bed, 6),
        ("chest_of_drawers", C::ChestOfDrawers, 7),
        ("plant", C::Plant, 8),
        ("sink", C::Sink, 9),
        ("toilet", C::Toilet, 10),
        ("stool", C::Stool, 11),
        ("towel", C::Towel, 12),
        ("tv_monitor", C::TvMonitor, 13),
        ("shower", C::Shower, 14),
        ("bathtub", C::Bathtub, 15),
        ("counter", C::Counter, 16),
        ("fireplace", C::Fireplace, 17),
        ("gym_equipment", C::GymEquipment, 18),
        ("seating", C::Seating, 19),
        ("clothes", C::Clothes, 20),
    ],
};

/// HM3D ObjectNav v1/v2 (2022 challenge on): 6 categories; the task id equals
/// the scene-annotation id.
pub const HM3D_OBJECTNAV: CategoryMap = CategoryMap {
    dataset: "hm3d",
    entries: &[
        ("chair", C::Chair, 0),
        ("bed", C::Bed, 1),
        ("plant", C::Plant, 2),
        ("toilet", C::Toilet, 3),
        ("tv_monitor", C::TvMonitor, 4),
        ("sofa", C::Sofa, 5),
    ],
};

/// Gibson ObjectNav as SemExp defines it (not a Habitat release): 6
/// categories with COCO names, in a different order from HM3D.
pub const GIBSON_OBJECTNAV: CategoryMap = CategoryMap {
    dataset: "gibson",
    entries: &[
        ("chair", C::Chair, 0),
        ("couch", C::Sofa, 1),
        ("potted plant", C::Plant, 2),
        ("bed", C::Bed, 3),
        ("toilet", C::Toilet, 4),
        ("tv", C::TvMonitor, 5),
    ],
};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_are_unique() {
        for &c in ObjectCategory::ALL {
            assert_eq!(ObjectCategory::from_name(c.name()).unwrap(), c);
        }
        for &r in RoomCategory::ALL {
            assert_eq!(RoomCategory::from_name(r.name()).unwrap(), r);
        }
        assert_eq!(
            RoomCategory::from_name("Living Room").unwrap(),
            RoomCategory::LivingRoom
        );
    }
}
