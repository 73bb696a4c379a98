//! Golden check of the category tables against Habitat's datasets
//! (`shared/reference/habitat.md` §3.3).

use homeseek_geometry::{GIBSON_OBJECTNAV, HM3D_OBJECTNAV, MP3D_OBJECTNAV, ObjectCategory};

/// `(task id, name, mpcat40)` exactly as MP3D's `category_to_task_category_id`
/// and `category_to_mp3d_category_id` give them.
const MP3D: [(u32, &str, u32); 21] = [
    (0, "chair", 3),
    (1, "table", 5),
    (2, "picture", 6),
    (3, "cabinet", 7),
    (4, "cushion", 8),
    (5, "sofa", 10),
    (6, "bed", 11),
    (7, "chest_of_drawers", 13),
    (8, "plant", 14),
    (9, "sink", 15),
    (10, "toilet", 18),
    (11, "stool", 19),
    (12, "towel", 20),
    (13, "tv_monitor", 22),
    (14, "shower", 23),
    (15, "bathtub", 25),
    (16, "counter", 26),
    (17, "fireplace", 27),
    (18, "gym_equipment", 33),
    (19, "seating", 34),
    (20, "clothes", 38),
];

#[test]
fn mp3d_table_is_habitats() {
    assert_eq!(MP3D_OBJECTNAV.entries.len(), 21);
    for (id, name, mpcat) in MP3D {
        let c = MP3D_OBJECTNAV.category(id).unwrap();
        assert_eq!(c.name(), name);
        assert_eq!(MP3D_OBJECTNAV.dataset_name(c), Some(name));
        assert_eq!(c.mpcat40_index(), mpcat, "{name}");
        assert_eq!(c.objectnav_task_id(), Some(id));
        assert_eq!(ObjectCategory::from_name(name).unwrap(), c);
    }
}

#[test]
fn hm3d_and_gibson_tables() {
    let hm3d = ["chair", "bed", "plant", "toilet", "tv_monitor", "sofa"];
    for (i, n) in hm3d.iter().enumerate() {
        assert_eq!(
            HM3D_OBJECTNAV.category_by_dataset_name(n).unwrap(),
            ObjectCategory::from_name(n).unwrap()
        );
        assert_eq!(
            HM3D_OBJECTNAV.task_id(ObjectCategory::from_name(n).unwrap()),
            Some(i as u32)
        );
    }
    let gibson = [
        ("chair", ObjectCategory::Chair),
        ("couch", ObjectCategory::Sofa),
        ("potted plant", ObjectCategory::Plant),
        ("bed", ObjectCategory::Bed),
        ("toilet", ObjectCategory::Toilet),
        ("tv", ObjectCategory::TvMonitor),
    ];
    for (i, (n, c)) in gibson.iter().enumerate() {
        assert_eq!(GIBSON_OBJECTNAV.category_by_dataset_name(n), Some(*c));
        assert_eq!(GIBSON_OBJECTNAV.task_id(*c), Some(i as u32));
    }
    assert_eq!(GIBSON_OBJECTNAV.task_id(ObjectCategory::Towel), None);
}

/// When the reference notes are beside the checkout (as in CI), parse their
/// MP3D table too, so the two cannot drift apart.
#[test]
fn mp3d_table_matches_the_reference_notes() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/reference/habitat.md");
    let Ok(text) = std::fs::read_to_string(&path) else {
        eprintln!(
            "{} not present; the literal golden table above still ran",
            path.display()
        );
        return;
    };
    let start = text
        .find("**MP3D, 21 categories**")
        .expect("the MP3D table heading");
    let mut rows = Vec::new();
    for line in text[start..]
        .lines()
        .skip(1)
        .take_while(|l| !l.starts_with("* "))
    {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        for chunk in [
            &cells[1..cells.len().min(4)],
            cells.get(5..8).unwrap_or(&[]),
        ] {
            if let [id, name, mpcat] = chunk
                && let (Ok(id), Ok(mpcat)) = (id.parse::<u32>(), mpcat.parse::<u32>())
            {
                rows.push((id, name.to_string(), mpcat));
            }
        }
    }
    rows.sort();
    assert_eq!(rows.len(), 21, "parsed {rows:?}");
    for (id, name, mpcat) in rows {
        let c = MP3D_OBJECTNAV.category(id).unwrap();
        assert_eq!((c.name(), c.mpcat40_index()), (name.as_str(), mpcat));
    }
}
