//! Any bytes as a mesh file (COLLADA, OBJ or STL, by the extension the first byte picks):
//! no panic, a refusal has a message, and a mesh that loads has finite vertices and
//! triangles that name them.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((&kind, bytes)) = data.split_first() else {
        return;
    };
    let extension = ["dae", "obj", "stl"][kind as usize % 3];
    let path =
        std::env::temp_dir().join(format!("workcell-fuzz-{}.{extension}", std::process::id()));
    std::fs::write(&path, bytes).expect("a scratch file");
    let scale = nalgebra::Vector3::new(1.0, 2.0, 0.5);
    match workcell_model::TriangleMesh::load(&path, &scale) {
        Err(message) => assert!(!message.is_empty()),
        Ok(mesh) => {
            assert!(!mesh.triangles.is_empty());
            assert!(
                mesh.vertices
                    .iter()
                    .all(|v| v.coords.iter().all(|x| x.is_finite()))
            );
            let n = mesh.vertices.len();
            assert!(mesh.triangles.iter().flatten().all(|&i| (i as usize) < n));
        }
    }
});
