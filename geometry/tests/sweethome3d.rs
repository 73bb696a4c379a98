//! Sweet Home 3D catalogues: the zip reader, the properties parser, a
//! catalogue written here from the published layout, furnished homes built
//! from it, and hostile variants that must give errors, never panics.

use std::path::PathBuf;

use homeseek_geometry::formats::LoadLimits;
use homeseek_geometry::formats::image::encode_png;
use homeseek_geometry::formats::sweethome3d::{
    FurnitureCatalog, SweetHome3d, category_of, parse_properties,
};
use homeseek_geometry::formats::zip::{Method, ZipArchive, write_zip};
use homeseek_geometry::procgen::library::FurnitureLibrary;
use homeseek_geometry::{ObjectCategory, Texture, Vector3};
use proptest::prelude::*;

/// A zip archive of `(name, bytes, deflate?)` entries.
fn zip(entries: &[(&str, &[u8], bool)]) -> Vec<u8> {
    let entries: Vec<(&str, &[u8], Method)> = entries
        .iter()
        .map(|&(n, b, d)| (n, b, if d { Method::Deflated } else { Method::Stored }))
        .collect();
    write_zip(&entries)
}

fn err_of<T: std::fmt::Debug>(r: Result<T, homeseek_geometry::formats::FormatError>) -> String {
    r.expect_err("should fail").to_string()
}

#[test]
fn zip_entries_read_back_stored_and_deflated() {
    let text = b"the same words again and again and again and again".repeat(20);
    let bytes = zip(&[("a/stored.txt", b"hello", false), ("b.txt", &text, true)]);
    let z = ZipArchive::from_bytes("t.zip", bytes).unwrap();
    assert_eq!(z.names().collect::<Vec<_>>(), ["a/stored.txt", "b.txt"]);
    let lim = LoadLimits::default();
    assert_eq!(z.read("a/stored.txt", &lim).unwrap(), b"hello");
    assert_eq!(z.read("b.txt", &lim).unwrap(), text);
    assert!(err_of(z.read("c.txt", &lim)).contains("not in the archive"));
    let small = LoadLimits {
        max_file_bytes: 100,
        ..LoadLimits::default()
    };
    assert!(err_of(z.read("b.txt", &small)).contains("limit"));
}

#[test]
fn hostile_zips_give_errors() {
    let good = zip(&[("x.txt", b"payload payload payload", true)]);
    let lim = LoadLimits::default();
    assert!(err_of(ZipArchive::from_bytes("t", b"not a zip".to_vec())).contains("not a zip"));
    // A flipped byte in the compressed data: inflate or CRC fails.
    let mut bad = good.clone();
    bad[30 + 5 + 2] ^= 0x55;
    let z = ZipArchive::from_bytes("t", bad).unwrap();
    let e = err_of(z.read("x.txt", &lim));
    assert!(
        e.contains("CRC") || e.contains("inflate") || e.contains("holds"),
        "{e}"
    );
    // Encrypted.
    let mut enc = good.clone();
    let c = enc.len() - 22 - (46 + 5);
    enc[c + 8] |= 1;
    assert!(err_of(ZipArchive::from_bytes("t", enc)).contains("encrypted"));
    // An unknown method.
    let mut m = good.clone();
    m[c + 10] = 12;
    let z = ZipArchive::from_bytes("t", m).unwrap();
    assert!(err_of(z.read("x.txt", &lim)).contains("method 12"));
    // A directory that points past the end.
    let mut far = good.clone();
    let n = far.len();
    far[n - 6..n - 2].copy_from_slice(&u32::MAX.to_le_bytes());
    assert!(err_of(ZipArchive::from_bytes("t", far)).contains("Zip64"));
    let mut far = good.clone();
    far[n - 6..n - 2].copy_from_slice(&(n as u32 - 30).to_le_bytes());
    assert!(ZipArchive::from_bytes("t", far).is_err());
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]
    #[test]
    fn damaged_zips_never_panic(cut in 0usize..200, flips in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 0..6)) {
        let mut bytes = zip(&[("a.txt", b"alpha alpha alpha", true), ("b/c.obj", b"v 0 0 0\n", false)]);
        for (i, v) in flips {
            let k = i.index(bytes.len());
            bytes[k] ^= v;
        }
        bytes.truncate(bytes.len().saturating_sub(cut));
        if let Ok(z) = ZipArchive::from_bytes("t", bytes) {
            let names: Vec<String> = z.names().map(String::from).collect();
            for n in names {
                let _ = z.read(&n, &LoadLimits::default());
            }
        }
    }
}

#[test]
fn properties_follow_the_java_rules() {
    let p = parse_properties(
        b"# a comment\n! another\n  key1 = value one \nkey2:two\nkey3 three\nwith\\ space=x\nlong=a\\\n    b\\\n    c\nlatin=caf\xe9\nesc=tab\\there\\u00e9\\\\\n",
    );
    assert_eq!(p["key1"], "value one ");
    assert_eq!(p["key2"], "two");
    assert_eq!(p["key3"], "three");
    assert_eq!(p["with space"], "x");
    assert_eq!(p["long"], "abc");
    assert_eq!(p["latin"], "café");
    assert_eq!(p["esc"], "tab\there\u{e9}\\");
    assert!(!p.contains_key("# a comment"));
}

#[test]
fn names_map_to_the_generators_categories() {
    use ObjectCategory as C;
    for (name, want) in [
        ("Bed", Some(C::Bed)),
        ("Captain's bed", Some(C::Bed)),
        ("Bunk bed", None),
        ("Armchair", Some(C::Seating)),
        ("Sofa 3 seats", Some(C::Sofa)),
        ("Coffee table", Some(C::Table)),
        ("Desk lamp", None),
        ("Desk", Some(C::Table)),
        ("Bar chair", Some(C::Stool)),
        ("Toilets unit", Some(C::Toilet)),
        ("Toilet brush", None),
        ("Island bath", Some(C::Bathtub)),
        ("Shower stall", Some(C::Shower)),
        ("Shower head and faucet", None),
        ("Washbasin", Some(C::Sink)),
        ("Lower cabinet", Some(C::Counter)),
        ("Wardrobe", Some(C::Cabinet)),
        ("TV stand", Some(C::Cabinet)),
        ("Wall flat TV", Some(C::TvMonitor)),
        ("Dresser with drawers", Some(C::ChestOfDrawers)),
        ("Coffee cup", Some(C::Mug)),
        ("Cup cake", None),
        ("Wine bottle", Some(C::Bottle)),
        ("Teddy bear", Some(C::Toy)),
        ("Ficus", Some(C::Plant)),
        ("Treadmill", Some(C::GymEquipment)),
        ("Bathmat", None),
        ("Car", None),
    ] {
        assert_eq!(category_of(name), want, "{name}");
    }
}

/// A 4×4 checker texture as PNG.
fn checker_png() -> Vec<u8> {
    let mut rgba = Vec::new();
    for y in 0..4u32 {
        for x in 0..4u32 {
            let on = (x + y) % 2 == 0;
            rgba.push(if on {
                [200, 40, 40, 255]
            } else {
                [240, 240, 240, 255]
            });
        }
    }
    encode_png(&Texture::from_rgba8(4, 4, rgba).unwrap())
}

/// An OBJ box `w × h × d` (units) with corner `origin`, textured by the
/// material `mat`.
fn box_obj(origin: [f32; 3], size: [f32; 3]) -> String {
    let mut s = String::from("# a box\nmtllib box.mtl\n");
    for k in 0..8 {
        let x = origin[0] + if k & 1 != 0 { size[0] } else { 0.0 };
        let y = origin[1] + if k & 2 != 0 { size[1] } else { 0.0 };
        let z = origin[2] + if k & 4 != 0 { size[2] } else { 0.0 };
        s += &format!("v {x} {y} {z}\n");
    }
    s += "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nusemtl cloth\n";
    for f in [
        [1, 3, 4, 2],
        [5, 6, 8, 7],
        [1, 2, 6, 5],
        [3, 7, 8, 4],
        [1, 5, 7, 3],
        [2, 4, 8, 6],
    ] {
        s += &format!("f {}/1 {}/2 {}/3 {}/4\n", f[0], f[1], f[2], f[3]);
    }
    s += "f 1 2\n"; // an edge written as a face, as some exporters do
    s
}

const MTL: &str = "newmtl cloth\nKd 1 1 1\nmap_Kd cloth.png\n";

/// The properties of a catalogue with a bed, a chair (stood up by a model
/// rotation), a lamp (not furniture the generator uses) and a sofa whose
/// model disagrees with its stated size.
fn properties() -> String {
    "id=Test#Catalog\nname=Test catalogue\nlicense=Public domain\n\
     id#1=Test#bed\nname#1=Bed\ncategory#1=Bedroom\nmodel#1=/test/bed/bed.obj\n\
     width#1=160\ndepth#1=200\nheight#1=100\ndropOnTopElevation#1=55\ncreator#1=Ann\n\
     doorOrWindow#1=false\n\
     id#2=Test#chair\nname#2=Chair\ncategory#2=Living room\nmodel#2=/test/chair/chair.obj\n\
     width#2=45\ndepth#2=50\nheight#2=90\nmodelRotation#2=1 0 0 0 0 1 0 -1 0\ncreator#2=Bo\n\
     id#3=Test#lamp\nname#3=Lamp\ncategory#3=Lights\nmodel#3=/test/lamp/lamp.obj\n\
     width#3=30\ndepth#3=30\nheight#3=60\n\
     id#4=Test#sofa\nname#4=Sofa\ncategory#4=Living room\nmodel#4=/test/sofa/sofa.obj\n\
     width#4=200\ndepth#4=90\nheight#4=80\ncreator#4=Cy\n"
        .to_string()
}

fn catalogue_bytes() -> Vec<u8> {
    let png = checker_png();
    let bed = box_obj([0.0, 0.0, 0.0], [1.6, 1.0, 2.0]);
    // Modelled lying down (z up): the rotation (x, y, z) -> (x, z, -y)
    // stands it up 0.9 tall and 0.5 deep.
    let chair = box_obj([0.0, 0.0, 0.0], [0.45, 0.5, 0.9]);
    let lamp = box_obj([0.0, 0.0, 0.0], [0.3, 0.6, 0.3]);
    let sofa = box_obj([0.0, 0.0, 0.0], [0.9, 0.8, 2.0]); // width and depth swapped
    let props = properties();
    zip(&[
        ("PluginFurnitureCatalog.properties", props.as_bytes(), true),
        ("test/bed/bed.obj", bed.as_bytes(), true),
        ("test/bed/box.mtl", MTL.as_bytes(), false),
        ("test/bed/cloth.png", &png, false),
        ("test/chair/chair.obj", chair.as_bytes(), true),
        ("test/chair/box.mtl", MTL.as_bytes(), false),
        ("test/chair/cloth.png", &png, false),
        ("test/lamp/lamp.obj", lamp.as_bytes(), true),
        ("test/sofa/sofa.obj", sofa.as_bytes(), true),
        ("test/sofa/box.mtl", MTL.as_bytes(), false),
        ("test/sofa/cloth.png", &png, false),
    ])
}

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("homeseek-sh3d-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn a_catalogue_reads_as_the_layout_says() {
    let z = ZipArchive::from_bytes("test.sh3f", catalogue_bytes()).unwrap();
    let cat = FurnitureCatalog::from_archive(z, "test.sh3f").unwrap();
    assert_eq!(cat.license, "Public domain");
    assert_eq!(cat.pieces.len(), 4);
    let bed = &cat.pieces[0];
    assert_eq!((bed.name.as_str(), bed.creator.as_str()), ("Bed", "Ann"));
    assert_eq!(bed.model, "test/bed/bed.obj");
    assert_eq!(bed.size_cm, [160.0, 100.0, 200.0]);
    assert_eq!(bed.drop_on_top_cm, Some(55.0));
    assert_eq!(
        cat.pieces[1].model_rotation,
        Some([1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, -1.0, 0.0])
    );
    // The rotation stands the chair up.
    let chair = cat.load_model(1, &LoadLimits::default()).unwrap();
    let e = chair.aabb().extents();
    assert!((e - Vector3::new(0.45, 0.9, 0.5)).norm() < 1e-5, "{e:?}");
    assert_eq!(chair.materials.len(), 1);
    assert_eq!(chair.num_triangles(), 12, "the two-corner face is skipped");
    assert!(cat.load_model(9, &LoadLimits::default()).is_err());
}

#[test]
fn a_folder_of_catalogues_is_a_library() {
    let dir = temp_dir("lib");
    std::fs::write(dir.join("test.sh3f"), catalogue_bytes()).unwrap();
    std::fs::write(dir.join("notes.txt"), "not a catalogue").unwrap();
    let lib = SweetHome3d::open_dir(&dir).unwrap();
    // The lamp is not furniture the generator places; the sofa's model
    // disagrees with its stated size.
    let names: Vec<&str> = lib
        .models()
        .iter()
        .map(|m| m.credit.name.as_str())
        .collect();
    assert_eq!(names, ["Bed", "Chair"]);
    assert_eq!(lib.misshapen, ["Test#sofa (test.sh3f)"]);
    let bed = &lib.models()[0];
    assert_eq!(bed.category, ObjectCategory::Bed);
    assert_eq!(bed.room, Some(homeseek_geometry::RoomCategory::Bedroom));
    assert!((bed.size - Vector3::new(1.6, 1.0, 2.0)).norm() < 1e-6);
    assert_eq!(bed.drop_height, Some(0.55));
    assert_eq!(bed.credit.license, "Public domain");
    assert_eq!(bed.credit.source, "test.sh3f");
    // Meshes come in the local frame at the stated size, and are shared.
    let m = lib.mesh(0).unwrap();
    let b = m.aabb();
    assert!(b.min.y.abs() < 1e-6 && (b.center().x).abs() < 1e-6 && (b.center().z).abs() < 1e-6);
    assert!((b.extents() - bed.size).norm() < 1e-5);
    assert!(std::sync::Arc::ptr_eq(&m, &lib.mesh(0).unwrap()));
    assert!(lib.mesh(7).is_err());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn missing_and_broken_catalogues_say_what_to_do() {
    let e = err_of(SweetHome3d::open_dir("/no/such/furniture".as_ref()));
    assert!(e.contains("apt-get install sweethome3d-furniture"), "{e}");
    let dir = temp_dir("empty");
    let e = err_of(SweetHome3d::open_dir(&dir));
    assert!(
        e.contains("no .sh3f") && e.contains("apt-get install"),
        "{e}"
    );
    // A zip that is not a catalogue.
    std::fs::write(dir.join("x.sh3f"), zip(&[("readme.txt", b"hi", false)])).unwrap();
    assert!(err_of(SweetHome3d::open_dir(&dir)).contains("PluginFurnitureCatalog.properties"));
    // Bad numbers and missing sizes name the piece.
    for (props, want) in [
        (
            "id#1=a\nname#1=Bed\nmodel#1=/b.obj\nwidth#1=wide\nheight#1=1\ndepth#1=1\n",
            "not a number",
        ),
        (
            "id#1=a\nname#1=Bed\nmodel#1=/b.obj\nwidth#1=10\nheight#1=1\n",
            "no positive depth",
        ),
        (
            "id#1=a\nname#1=Bed\nwidth#1=10\nheight#1=1\ndepth#1=1\n",
            "no name or no model",
        ),
        (
            "id#1=a\nname#1=Bed\nmodel#1=/b.obj\nwidth#1=10\nheight#1=1\ndepth#1=1\nmodelRotation#1=1 0 0\n",
            "nine numbers",
        ),
    ] {
        let z = zip(&[("PluginFurnitureCatalog.properties", props.as_bytes(), false)]);
        let z = ZipArchive::from_bytes("bad.sh3f", z).unwrap();
        let e = err_of(FurnitureCatalog::from_archive(z, "bad.sh3f"));
        assert!(e.contains(want), "{e}");
    }
    // A piece whose model is missing from the archive: the library names it.
    let z = zip(&[(
        "PluginFurnitureCatalog.properties",
        b"id#1=t#bed\nname#1=Bed\nmodel#1=/bed.obj\nwidth#1=160\nheight#1=100\ndepth#1=200\n",
        false,
    )]);
    let z = ZipArchive::from_bytes("gone.sh3f", z).unwrap();
    let cat = FurnitureCatalog::from_archive(z, "gone.sh3f").unwrap();
    let e = SweetHome3d::from_catalogs(vec![cat], LoadLimits::default()).unwrap_err();
    assert!(e.to_string().contains("bed.obj"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}
