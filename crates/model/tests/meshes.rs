//! Meshes in robot descriptions (docs/robots.md, "Meshes"): STL, OBJ and COLLADA files made
//! here with known volume and bounds, where `package://` paths lead, and the capsule that
//! covers a link's mesh.

use std::path::{Path, PathBuf};

use nalgebra::{Point3, Vector3};
use workcell_model::{
    Model, TriangleMesh, capsule_volume, covering_capsule, covering_capsules, resolve_mesh_path,
};

fn folder(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("workcell-meshes-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The unit cube about the origin as 12 outward triangles.
fn cube() -> Vec<[[f32; 3]; 3]> {
    let corner = |k: usize| {
        [
            if k & 1 == 0 { -0.5 } else { 0.5 },
            if k & 2 == 0 { -0.5 } else { 0.5 },
            if k & 4 == 0 { -0.5 } else { 0.5 },
        ]
    };
    // Each face as four corners, counter-clockwise from outside.
    let faces = [
        [0, 2, 3, 1], // -z
        [4, 5, 7, 6], // +z
        [0, 1, 5, 4], // -y
        [2, 6, 7, 3], // +y
        [0, 4, 6, 2], // -x
        [1, 3, 7, 5], // +x
    ];
    faces
        .iter()
        .flat_map(|f| {
            [
                [corner(f[0]), corner(f[1]), corner(f[2])],
                [corner(f[0]), corner(f[2]), corner(f[3])],
            ]
        })
        .collect()
}

/// A closed cylinder along z, radius `r`, length `l`, its rims as `n`-gons.
fn cylinder(r: f32, l: f32, n: usize) -> Vec<[[f32; 3]; 3]> {
    let rim = |k: usize, z: f32| {
        let a = k as f32 / n as f32 * std::f32::consts::TAU;
        [r * a.cos(), r * a.sin(), z]
    };
    let (top, bottom) = (l / 2.0, -l / 2.0);
    let mut triangles = Vec::new();
    for k in 0..n {
        let j = (k + 1) % n;
        triangles.push([rim(k, bottom), rim(j, bottom), rim(j, top)]);
        triangles.push([rim(k, bottom), rim(j, top), rim(k, top)]);
        triangles.push([[0.0, 0.0, top], rim(k, top), rim(j, top)]);
        triangles.push([[0.0, 0.0, bottom], rim(j, bottom), rim(k, bottom)]);
    }
    triangles
}

fn binary_stl(path: &Path, triangles: &[[[f32; 3]; 3]]) {
    let mut bytes = vec![0u8; 80];
    bytes.extend((triangles.len() as u32).to_le_bytes());
    for t in triangles {
        bytes.extend([0f32; 3].iter().flat_map(|x| x.to_le_bytes()));
        for v in t {
            bytes.extend(v.iter().flat_map(|x| x.to_le_bytes()));
        }
        bytes.extend([0u8; 2]);
    }
    std::fs::write(path, bytes).unwrap();
}

fn ascii_stl(path: &Path, triangles: &[[[f32; 3]; 3]]) {
    let mut text = String::from("solid made\n");
    for t in triangles {
        text.push_str(" facet normal 0 0 0\n  outer loop\n");
        for v in t {
            text.push_str(&format!("   vertex {} {} {}\n", v[0], v[1], v[2]));
        }
        text.push_str("  endloop\n endfacet\n");
    }
    text.push_str("endsolid made\n");
    std::fs::write(path, text).unwrap();
}

fn obj(path: &Path, triangles: &[[[f32; 3]; 3]]) {
    let mut text = String::new();
    for t in triangles {
        for v in t {
            text.push_str(&format!("v {} {} {}\n", v[0], v[1], v[2]));
        }
    }
    for k in 0..triangles.len() {
        text.push_str(&format!("f {} {} {}\n", 3 * k + 1, 3 * k + 2, 3 * k + 3));
    }
    std::fs::write(path, text).unwrap();
}

fn collada(path: &Path, triangles: &[[[f32; 3]; 3]]) {
    let positions: Vec<String> = triangles
        .iter()
        .flat_map(|t| t.iter().flat_map(|v| v.iter().map(|x| x.to_string())))
        .collect();
    let indices: Vec<String> = (0..3 * triangles.len()).map(|k| k.to_string()).collect();
    let text = format!(
        r##"<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="meter" meter="1"/><up_axis>Z_UP</up_axis></asset>
  <library_geometries>
    <geometry id="shape" name="shape">
      <mesh>
        <source id="shape-positions">
          <float_array id="shape-positions-array" count="{count}">{positions}</float_array>
          <technique_common>
            <accessor source="#shape-positions-array" count="{vertices}" stride="3">
              <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
            </accessor>
          </technique_common>
        </source>
        <vertices id="shape-vertices"><input semantic="POSITION" source="#shape-positions"/></vertices>
        <triangles count="{triangles}">
          <input semantic="VERTEX" source="#shape-vertices" offset="0"/>
          <p>{indices}</p>
        </triangles>
      </mesh>
    </geometry>
  </library_geometries>
  <library_visual_scenes>
    <visual_scene id="scene">
      <node id="node"><instance_geometry url="#shape"/></node>
    </visual_scene>
  </library_visual_scenes>
  <scene><instance_visual_scene url="#scene"/></scene>
</COLLADA>
"##,
        count = positions.len(),
        positions = positions.join(" "),
        vertices = 3 * triangles.len(),
        triangles = triangles.len(),
        indices = indices.join(" "),
    );
    std::fs::write(path, text).unwrap();
}

#[test]
fn a_cube_reads_the_same_from_every_format_with_its_volume_and_bounds() {
    let dir = folder("formats");
    let files = [
        ("cube_binary.stl", binary_stl as fn(&Path, &[[[f32; 3]; 3]])),
        ("cube_ascii.stl", ascii_stl),
        ("cube.obj", obj),
        ("cube.dae", collada),
    ];
    for (name, write) in files {
        let path = dir.join(name);
        write(&path, &cube());
        let mesh = TriangleMesh::load(&path, &Vector3::repeat(1.0))
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(mesh.triangles.len(), 12, "{name}");
        assert!(
            (mesh.volume() - 1.0).abs() < 1e-6,
            "{name}: {}",
            mesh.volume()
        );
        let (low, high) = mesh.bounds();
        assert!((low.coords - Vector3::repeat(-0.5)).norm() < 1e-6, "{name}");
        assert!((high.coords - Vector3::repeat(0.5)).norm() < 1e-6, "{name}");
        // Scaled per axis: the volume by the product.
        let scaled = TriangleMesh::load(&path, &Vector3::new(2.0, 0.5, 3.0)).unwrap();
        assert!((scaled.volume() - 3.0).abs() < 1e-5, "{name}");
    }
}

#[test]
fn a_cylinder_meshs_covering_capsule_is_the_cylinders_own() {
    let dir = folder("cylinder");
    let path = dir.join("cylinder.stl");
    let (r, l, n) = (0.05f32, 0.4f32, 64);
    binary_stl(&path, &cylinder(r, l, n));
    let mesh = TriangleMesh::load(&path, &Vector3::repeat(1.0)).unwrap();
    // An n-gon's area is n/(2π) sin(2π/n) of its circle's.
    let polygon = n as f64 / std::f64::consts::TAU * (std::f64::consts::TAU / n as f64).sin();
    let expected = std::f64::consts::PI * 0.05f64.powi(2) * 0.4 * polygon;
    assert!(
        (mesh.volume() / expected - 1.0).abs() < 1e-5,
        "{}",
        mesh.volume()
    );
    let (a, b, radius) = covering_capsule(&mesh.vertices);
    // The vertices lie on the rims: the tightest covering capsule has the cylinder's radius
    // and its faces' centres as ends.
    assert!((radius - f64::from(r)).abs() < 1e-6, "radius {radius}");
    assert!(((b - a).norm() - f64::from(l)).abs() < 1e-6, "{a} {b}");
    assert!((a.coords.xy().norm() < 1e-6) && (b.coords.xy().norm() < 1e-6));
}

#[test]
fn a_covering_capsule_covers_every_point() {
    use rand::{RngExt, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    for _ in 0..50 {
        let stretch = Vector3::new(rng.random_range(0.1..1.0), rng.random_range(0.1..1.0), 1.0);
        let points: Vec<Point3<f64>> = (0..200)
            .map(|_| {
                Point3::from(
                    Vector3::new(
                        rng.random_range(-1.0..1.0),
                        rng.random_range(-1.0..1.0),
                        rng.random_range(-1.0..1.0),
                    )
                    .component_mul(&stretch),
                )
            })
            .collect();
        let (a, b, radius) = covering_capsule(&points);
        for p in &points {
            let distance = (workcell_model::closest_on_segment(p, &a, &b) - p).norm();
            assert!(
                distance <= radius + 1e-9,
                "{p} lies {distance} > {radius} from the axis"
            );
        }
    }
}

#[test]
fn package_paths_are_found_beside_the_urdf_or_on_the_search_path_and_misses_say_where() {
    let dir = folder("packages");
    let package = dir.join("my_robot_description");
    std::fs::create_dir_all(package.join("meshes")).unwrap();
    std::fs::create_dir_all(package.join("urdf")).unwrap();
    let mesh = package.join("meshes/link.stl");
    binary_stl(&mesh, &cube());
    let urdf_dir = package.join("urdf");
    let found = resolve_mesh_path(
        "package://my_robot_description/meshes/link.stl",
        &urdf_dir,
        &[],
    )
    .expect("found through the URDF's folders");
    assert_eq!(found, mesh);
    // Elsewhere, through the search path.
    let elsewhere = folder("elsewhere");
    let found = resolve_mesh_path(
        "package://my_robot_description/meshes/link.stl",
        &elsewhere,
        std::slice::from_ref(&dir),
    )
    .expect("found through the search path");
    assert_eq!(found, mesh);
    // file:// and relative paths.
    let uri = format!("file://{}", mesh.display());
    assert_eq!(resolve_mesh_path(&uri, &elsewhere, &[]).unwrap(), mesh);
    assert_eq!(
        resolve_mesh_path("../meshes/link.stl", &urdf_dir, &[]).unwrap(),
        urdf_dir.join("../meshes/link.stl")
    );
    let missing = resolve_mesh_path("package://other_robot/meshes/link.stl", &elsewhere, &[dir])
        .expect_err("no such package");
    assert!(
        missing.contains("package `other_robot` has no such file; tried")
            && missing.contains("other_robot/meshes/link.stl")
            && missing.contains("ROS_PACKAGE_PATH"),
        "{missing}"
    );
}

#[test]
fn a_urdf_with_mesh_box_and_cylinder_collisions_loads_each_as_a_covering_capsule() {
    let dir = folder("urdf");
    std::fs::create_dir_all(dir.join("meshes")).unwrap();
    binary_stl(&dir.join("meshes/upper.stl"), &cylinder(0.05, 0.4, 32));
    let urdf = r#"<robot name="meshy">
  <link name="base"><collision><geometry><box size="0.2 0.2 0.1"/></geometry></collision></link>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="upper"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="10" velocity="1"/>
  </joint>
  <link name="upper">
    <inertial><mass value="1.0"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision>
      <origin xyz="0 0 0.3" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/upper.stl" scale="1 1 2"/></geometry>
    </collision>
    <collision><geometry><cylinder radius="0.06" length="0.1"/></geometry></collision>
  </link>
</robot>
"#;
    let path = dir.join("meshy.urdf");
    std::fs::write(&path, urdf).unwrap();
    let model = Model::from_urdf_file(&path).expect("the mesh robot loads");
    let capsules = model.capsules();
    assert_eq!(capsules.len(), 3);
    let upper = capsules
        .iter()
        .find(|c| {
            c.fit
                .as_ref()
                .is_some_and(|f| f.geometry.starts_with("mesh"))
        })
        .expect("the mesh's capsule");
    // Scaled to 0.8 m along z and lifted 0.3 m: from z = -0.1 to 0.7, radius 0.05.
    assert!((upper.radius - 0.05).abs() < 1e-6, "{upper:?}");
    let (low, high) = (upper.a.z.min(upper.b.z), upper.a.z.max(upper.b.z));
    assert!(
        (low + 0.1).abs() < 1e-6 && (high - 0.7).abs() < 1e-6,
        "{upper:?}"
    );
    let ratio = upper
        .fit
        .as_ref()
        .unwrap()
        .volume_ratio
        .expect("a closed mesh");
    assert!((1.0..1.2).contains(&ratio), "capsule / mesh volume {ratio}");
    let cylinder = capsules
        .iter()
        .find(|c| c.fit.as_ref().is_some_and(|f| f.geometry == "cylinder"))
        .expect("the cylinder's capsule");
    assert!(
        (cylinder.radius - 0.06).abs() < 1e-12
            && ((cylinder.b - cylinder.a).norm() - 0.1).abs() < 1e-12
    );
    let base = capsules
        .iter()
        .find(|c| c.fit.as_ref().is_some_and(|f| f.geometry == "box"))
        .expect("the box's capsule");
    // It covers the box's corners.
    for k in 0..8 {
        let corner = Point3::new(
            if k & 1 == 0 { -0.1 } else { 0.1 },
            if k & 2 == 0 { -0.1 } else { 0.1 },
            if k & 4 == 0 { -0.05 } else { 0.05 },
        );
        let d = (workcell_model::closest_on_segment(&corner, &base.a, &base.b) - corner).norm();
        assert!(d <= base.radius + 1e-9);
    }
}

#[test]
fn unreadable_meshes_are_refused_with_the_file_and_what_is_wrong() {
    let dir = folder("bad");
    let empty = dir.join("empty.stl");
    std::fs::write(&empty, "solid nothing\nendsolid nothing\n").unwrap();
    let message = TriangleMesh::load(&empty, &Vector3::repeat(1.0)).expect_err("no triangles");
    assert!(
        message.contains("empty.stl") && message.contains("no triangles"),
        "{message}"
    );
    let garbage = dir.join("garbage.xyz");
    std::fs::write(&garbage, "not a mesh at all").unwrap();
    let message = TriangleMesh::load(&garbage, &Vector3::repeat(1.0)).expect_err("no format");
    assert!(
        message.contains("garbage.xyz") && message.contains("cannot be read"),
        "{message}"
    );
    let missing =
        TriangleMesh::load(&dir.join("gone.stl"), &Vector3::repeat(1.0)).expect_err("no file");
    assert!(
        missing.contains("gone.stl") && missing.contains("does not exist"),
        "{missing}"
    );
    // Never a device: it would be read without end.
    let device =
        TriangleMesh::load(Path::new("/dev/zero"), &Vector3::repeat(1.0)).expect_err("not a file");
    assert!(device.contains("is not a regular file"), "{device}");
}

#[test]
fn a_package_folder_given_to_the_loader_is_searched_first() {
    // The description and its meshes in unrelated folders, as when a URDF is exported from
    // xacro into a scene's folder while the meshes stay in their package.
    let packages = folder("given_packages");
    let mesh_dir = packages.join("arm_description/meshes");
    std::fs::create_dir_all(&mesh_dir).unwrap();
    binary_stl(&mesh_dir.join("link.stl"), &cube());
    let cell = folder("given_cell");
    let urdf = r#"<robot name="packaged">
  <link name="base"><collision><geometry><sphere radius="0.1"/></geometry></collision></link>
  <joint name="j1" type="continuous"><parent link="base"/><child link="link"/><axis xyz="0 0 1"/></joint>
  <link name="link">
    <inertial><mass value="1.0"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><geometry><mesh filename="package://arm_description/meshes/link.stl"/></geometry></collision>
  </link>
</robot>
"#;
    let path = cell.join("packaged.urdf");
    std::fs::write(&path, urdf).unwrap();
    let missing = Model::from_urdf_file(&path).expect_err("not beside the URDF");
    let message = missing.to_string();
    assert!(
        message.contains("package `arm_description` has no such file")
            && message.contains("robot.package_path")
            && message.contains("--package-path"),
        "{message}"
    );
    let model = Model::from_urdf_file_with_packages(&path, std::slice::from_ref(&packages))
        .expect("found in the folder given");
    let fit = model.capsules()[1].fit.as_ref().unwrap();
    assert_eq!(
        fit.geometry,
        "mesh package://arm_description/meshes/link.stl"
    );
}

/// The triangles of an axis-aligned box from `low` to `high` (8 vertices, 12 triangles),
/// appended to `points` and `triangles`.
fn box_mesh(
    low: [f64; 3],
    high: [f64; 3],
    points: &mut Vec<Point3<f64>>,
    triangles: &mut Vec<[u32; 3]>,
) {
    let first = points.len() as u32;
    let cuboid = TriangleMesh::cuboid(Point3::from(low), Point3::from(high));
    points.extend(cuboid.vertices);
    triangles.extend(cuboid.triangles.iter().map(|t| t.map(|i| first + i)));
}

#[test]
fn a_bent_mesh_is_covered_by_a_few_capsules_and_a_plain_one_by_one() {
    // An L of two 0.5 m bars, 6 cm thick: one capsule would have to span the bend.
    let (mut points, mut triangles) = (Vec::new(), Vec::new());
    box_mesh(
        [0.0, 0.0, 0.0],
        [0.5, 0.06, 0.06],
        &mut points,
        &mut triangles,
    );
    box_mesh(
        [0.0, 0.0, 0.0],
        [0.06, 0.5, 0.06],
        &mut points,
        &mut triangles,
    );
    let volume = |parts: &[(Point3<f64>, Point3<f64>, f64)]| -> f64 {
        parts
            .iter()
            .map(|(a, b, r)| capsule_volume((b - a).norm(), *r))
            .sum()
    };
    let single = covering_capsule(&points);
    let parts = covering_capsules(&points, &triangles, 3);
    assert!(parts.len() >= 2, "{parts:?}");
    assert!(
        volume(&parts) < 0.8_f64.powi(parts.len() as i32 - 1) * volume(&[single]),
        "{} against one capsule's {}",
        volume(&parts),
        volume(&[single])
    );
    // Every vertex, and every point along every edge, lies in some capsule.
    let covered = |p: &Point3<f64>| {
        parts
            .iter()
            .any(|(a, b, r)| (workcell_model::closest_on_segment(p, a, b) - p).norm() <= r + 1e-9)
    };
    for t in &triangles {
        for e in 0..3 {
            let (p, q) = (points[t[e] as usize], points[t[(e + 1) % 3] as usize]);
            for s in 0..=20 {
                let x = p + (q - p) * (s as f64 / 20.0);
                assert!(covered(&x), "{x} is outside every capsule");
            }
        }
    }
    // A straight cylinder keeps its one capsule.
    let (mut points, mut triangles) = (Vec::new(), Vec::new());
    for (k, t) in cylinder(0.05, 0.8, 32).iter().enumerate() {
        for v in t {
            points.push(Point3::new(v[0] as f64, v[1] as f64, v[2] as f64));
        }
        let first = 3 * k as u32;
        triangles.push([first, first + 1, first + 2]);
    }
    assert_eq!(covering_capsules(&points, &triangles, 3).len(), 1);
}

#[test]
fn a_collada_mesh_naming_vertices_it_lacks_is_an_error_not_a_panic() {
    let dir = folder("collada_bad");
    let path = dir.join("broken.dae");
    collada(&path, &cube());
    // The indices name vertex 77 of a 36-vertex source.
    let text = std::fs::read_to_string(&path).unwrap();
    let broken = text.replacen("<p>0 1 2 ", "<p>77 1 2 ", 1);
    assert_ne!(text, broken);
    std::fs::write(&path, broken).unwrap();
    let message = TriangleMesh::load(&path, &Vector3::repeat(1.0)).expect_err("malformed");
    assert!(
        message.contains("broken.dae") && message.contains("malformed"),
        "{message}"
    );
    // A URDF that uses it as a collision mesh says which link.
    let urdf = dir.join("arm.urdf");
    std::fs::write(&urdf, one_link_urdf("<mesh filename=\"broken.dae\"/>")).unwrap();
    let message = Model::from_urdf_file(&urdf)
        .expect_err("the mesh does not load")
        .to_string();
    assert!(
        message.contains("link \"arm\"") && message.contains("broken.dae"),
        "{message}"
    );
}

#[test]
fn a_collada_node_hierarchy_may_be_deep_but_not_unbounded() {
    let dir = folder("collada_deep");
    let path = dir.join("plain.dae");
    collada(&path, &cube());
    let text = std::fs::read_to_string(&path).unwrap();
    let nested = |levels: usize| {
        let open: String = (0..levels).map(|k| format!("<node id=\"n{k}\">")).collect();
        text.replacen(
            "<node id=\"node\"><instance_geometry url=\"#shape\"/></node>",
            &format!(
                "{open}<instance_geometry url=\"#shape\"/>{}",
                "</node>".repeat(levels)
            ),
            1,
        )
    };
    // A chain of 200 nodes (a skeleton, say) reads as the plain file does.
    let deep = dir.join("deep.dae");
    std::fs::write(&deep, nested(200)).unwrap();
    let plain = TriangleMesh::load(&path, &Vector3::repeat(1.0)).unwrap();
    let read = TriangleMesh::load(&deep, &Vector3::repeat(1.0)).expect("200 levels are fine");
    assert_eq!(read.triangles.len(), plain.triangles.len());
    // A hundred thousand levels would exhaust the reader's stack: refused.
    let abyss = dir.join("abyss.dae");
    std::fs::write(&abyss, nested(100_000)).unwrap();
    let message = TriangleMesh::load(&abyss, &Vector3::repeat(1.0)).expect_err("too deep");
    assert!(
        message.contains("abyss.dae") && message.contains("more than the 256"),
        "{message}"
    );
}

#[test]
fn mesh_coordinates_are_bounded_as_urdf_lengths_are() {
    let dir = folder("huge");
    let path = dir.join("huge.stl");
    let huge: Vec<[[f32; 3]; 3]> = cube()
        .iter()
        .map(|t| t.map(|v| v.map(|x| x * 1e30)))
        .collect();
    binary_stl(&path, &huge);
    let message = TriangleMesh::load(&path, &Vector3::repeat(1.0)).expect_err("too far");
    assert!(
        message.contains("huge.stl") && message.contains("at most 1e6 m"),
        "{message}"
    );
    // A scale takes a mesh out of bounds too.
    let unit = dir.join("unit.stl");
    binary_stl(&unit, &cube());
    assert!(TriangleMesh::load(&unit, &Vector3::repeat(1.0)).is_ok());
    let message = TriangleMesh::load(&unit, &Vector3::repeat(1e7)).expect_err("scaled too far");
    assert!(message.contains("at most 1e6 m"), "{message}");
}

#[test]
fn a_package_path_may_not_leave_its_package() {
    let dir = folder("escape");
    let package = dir.join("pkg");
    std::fs::create_dir_all(package.join("meshes")).unwrap();
    binary_stl(&package.join("meshes/part.stl"), &cube());
    binary_stl(&dir.join("secret.stl"), &cube());
    let packages = [dir.clone()];
    assert!(resolve_mesh_path("package://pkg/meshes/part.stl", &dir, &packages).is_ok());
    for escape in [
        "package://pkg/../secret.stl",
        "package://pkg/meshes/../../secret.stl",
        "package://../secret.stl",
        "package://pkg//etc/passwd",
    ] {
        let message = resolve_mesh_path(escape, &dir, &packages).expect_err(escape);
        assert!(
            message.contains("may not leave its package"),
            "{escape}: {message}"
        );
    }
}

#[test]
fn a_mesh_path_that_is_a_folder_or_a_device_says_what_it_is() {
    let dir = folder("kinds");
    std::fs::create_dir_all(dir.join("meshes.stl")).unwrap();
    let folder_message =
        resolve_mesh_path("meshes.stl", &dir, &[]).expect_err("a folder is not a mesh");
    assert!(folder_message.contains("is a folder"), "{folder_message}");
    let device = resolve_mesh_path("file:///dev/null", &dir, &[]).expect_err("a device");
    assert!(
        device.contains("/dev/null") && device.contains("not a regular file"),
        "{device}"
    );
    let missing = resolve_mesh_path("gone.stl", &dir, &[]).expect_err("missing");
    assert!(missing.contains("does not exist"), "{missing}");
}

/// A one-joint arm whose moving link, `arm`, collides as `geometry`.
fn one_link_urdf(geometry: &str) -> String {
    format!(
        r#"<robot name="one">
  <link name="base"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="10" velocity="1"/>
  </joint>
  <link name="arm">
    <inertial><mass value="1.0"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><geometry>{geometry}</geometry></collision>
  </link>
</robot>
"#
    )
}
