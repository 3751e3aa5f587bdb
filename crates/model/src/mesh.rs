//! Triangle meshes of robot descriptions (STL, OBJ, COLLADA, read with `mesh-loader`), where
//! their files are (relative, `package://` and `file://` paths), and the capsule that covers
//! one (docs/robots.md, "Meshes").

use std::path::{Path, PathBuf};

use nalgebra::{Matrix3, Point3, SymmetricEigen, Vector3};

/// A triangle mesh in its file's frame, scaled.
#[derive(Debug, Clone, PartialEq)]
pub struct TriangleMesh {
    pub vertices: Vec<Point3<f64>>,
    /// Vertex indices, counter-clockwise seen from outside for a closed mesh.
    pub triangles: Vec<[u32; 3]>,
}

impl TriangleMesh {
    /// The largest mesh file read (bytes).
    pub const MAX_FILE_BYTES: u64 = 256 << 20;
    /// The largest coordinate of a vertex, scaled (m): a URDF's bound on lengths.
    pub const MAX_COORDINATE: f64 = crate::input::MAX_MAGNITUDE;
    /// How deep the elements of an XML mesh (COLLADA) may nest: node hierarchies of real
    /// files are tens of levels deep, and the COLLADA reader recurses on them.
    pub const MAX_XML_DEPTH: usize = 256;

    /// Reads the mesh file at `path` (its format from its contents and extension: `.stl`,
    /// binary or ASCII; `.obj`; `.dae`), every mesh in it merged, each vertex scaled by
    /// `scale` per axis.
    pub fn load(path: &Path, scale: &Vector3<f64>) -> Result<TriangleMesh, String> {
        // A regular file of bounded size only: never a device or a pipe.
        let size = regular_file(path).map_err(|why| format!("mesh file {why}"))?;
        if size > TriangleMesh::MAX_FILE_BYTES {
            return Err(format!(
                "mesh file {} is {size} bytes, more than the {} a mesh may have",
                path.display(),
                TriangleMesh::MAX_FILE_BYTES
            ));
        }
        let bytes = std::fs::read(path)
            .map_err(|e| format!("mesh file {} cannot be read: {e}", path.display()))?;
        if let Some(depth) = xml_nesting_beyond(&bytes, TriangleMesh::MAX_XML_DEPTH) {
            return Err(format!(
                "mesh file {}: elements nest {depth} levels deep, more than the {} a mesh \
                 may have",
                path.display(),
                TriangleMesh::MAX_XML_DEPTH
            ));
        }
        let loader = mesh_loader::Loader::default().merge_meshes(true);
        let scene = quietly(|| loader.load_from_slice(&bytes, path))
            .map_err(|e| format!("mesh file {} cannot be read: {e}", path.display()))?;
        let mesh = mesh_loader::Mesh::merge(scene.meshes);
        let vertices: Vec<Point3<f64>> = mesh
            .vertices
            .iter()
            .map(|v| {
                Point3::new(
                    f64::from(v[0]) * scale.x,
                    f64::from(v[1]) * scale.y,
                    f64::from(v[2]) * scale.z,
                )
            })
            .collect();
        if let Some(k) = vertices
            .iter()
            .position(|v| !v.coords.iter().all(|x| x.is_finite()))
        {
            return Err(format!(
                "mesh file {}: vertex {} is not finite",
                path.display(),
                k + 1
            ));
        }
        let limit = TriangleMesh::MAX_COORDINATE;
        if let Some(k) = (vertices.iter()).position(|v| v.coords.amax() > limit) {
            return Err(format!(
                "mesh file {}: vertex {} lies {} m from the origin (scaled); a coordinate may \
                 be at most {limit:e} m",
                path.display(),
                k + 1,
                crate::input::shown_number(vertices[k].coords.amax())
            ));
        }
        let triangles = mesh.faces;
        if triangles.is_empty() {
            return Err(format!("mesh file {} holds no triangles", path.display()));
        }
        if let Some(face) = triangles
            .iter()
            .find(|f| f.iter().any(|&i| i as usize >= vertices.len()))
        {
            return Err(format!(
                "mesh file {}: a triangle names vertex {} of {}",
                path.display(),
                face.iter().max().copied().unwrap_or(0) + 1,
                vertices.len()
            ));
        }
        Ok(TriangleMesh {
            vertices,
            triangles,
        })
    }

    /// The axis-aligned box from `low` to `high` as a closed mesh (8 vertices, 12
    /// triangles, counter-clockwise seen from outside): for tests and generated cells.
    pub fn cuboid(low: Point3<f64>, high: Point3<f64>) -> TriangleMesh {
        let vertices = (0..8)
            .map(|k| {
                let pick =
                    |axis: usize, bit: usize| if k & bit == 0 { low[axis] } else { high[axis] };
                Point3::new(pick(0, 1), pick(1, 2), pick(2, 4))
            })
            .collect();
        let mut triangles = Vec::with_capacity(12);
        for [a, b, c, d] in [
            [0, 2, 3, 1],
            [4, 5, 7, 6],
            [0, 1, 5, 4],
            [2, 6, 7, 3],
            [0, 4, 6, 2],
            [1, 3, 7, 5],
        ] {
            triangles.push([a, b, c]);
            triangles.push([a, c, d]);
        }
        TriangleMesh {
            vertices,
            triangles,
        }
    }

    /// The volume a closed mesh encloses (the divergence theorem over its triangles; its
    /// magnitude, whichever way they wind).
    pub fn volume(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| self.vertices[i as usize].coords);
                a.dot(&b.cross(&c)) / 6.0
            })
            .sum::<f64>()
            .abs()
    }

    /// The smallest and largest coordinates of its vertices.
    pub fn bounds(&self) -> (Point3<f64>, Point3<f64>) {
        let mut low = Point3::from(Vector3::repeat(f64::INFINITY));
        let mut high = Point3::from(Vector3::repeat(f64::NEG_INFINITY));
        for v in &self.vertices {
            low = low.inf(v);
            high = high.sup(v);
        }
        (low, high)
    }
}

/// `path` for mesh `filename` when it is a regular file, or what it is instead (`hint` added
/// to a path that does not exist).
fn found(path: &Path, filename: &str, hint: &str) -> Result<PathBuf, String> {
    match regular_file(path) {
        Ok(_) => Ok(path.to_path_buf()),
        Err(why) if !path.exists() => Err(format!("mesh `{filename}`: {why}{hint}")),
        Err(why) => Err(format!("mesh `{filename}`: {why}")),
    }
}

/// The size of the regular file at `path`, or what it is instead: missing, a folder, or
/// something that is not a file (a pipe, a device).
fn regular_file(path: &Path) -> Result<u64, String> {
    let shown = path.display();
    match std::fs::metadata(path) {
        Err(_) => Err(format!("{shown} does not exist")),
        Ok(m) if m.is_dir() => Err(format!("{shown} is a folder, not a file")),
        Ok(m) if !m.is_file() => Err(format!(
            "{shown} is not a regular file (a pipe or a device?)"
        )),
        Ok(m) => Ok(m.len()),
    }
}

/// When `bytes` is an XML document whose elements nest deeper than `limit`, the depth
/// reached (`limit` + 1); `None` for anything else, a malformed document included (the mesh
/// reader says what is wrong with it).
fn xml_nesting_beyond(bytes: &[u8], limit: usize) -> Option<usize> {
    let start = bytes.strip_prefix(b"\xef\xbb\xbf").unwrap_or(bytes);
    if start.iter().find(|b| !b.is_ascii_whitespace()) != Some(&b'<') {
        return None;
    }
    let mut reader = quick_xml::Reader::from_reader(start);
    let mut buffer = Vec::new();
    let mut depth = 0usize;
    loop {
        match reader.read_event_into(&mut buffer) {
            Ok(quick_xml::events::Event::Start(_)) => {
                depth += 1;
                if depth > limit {
                    return Some(depth);
                }
            }
            Ok(quick_xml::events::Event::End(_)) => depth = depth.saturating_sub(1),
            Ok(quick_xml::events::Event::Eof) | Err(_) => return None,
            Ok(_) => {}
        }
        buffer.clear();
    }
}

/// Runs the mesh reader on a file, turning a panic inside it (a COLLADA file whose indices
/// name vertices it does not have, say) into an error, and keeping its message off the
/// terminal; other threads' panics are reported as ever.
fn quietly<T>(read: impl FnOnce() -> std::io::Result<T>) -> Result<T, String> {
    thread_local! {
        static READING: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
    }
    static HOOK: std::sync::Once = std::sync::Once::new();
    HOOK.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if !READING.with(std::cell::Cell::get) {
                previous(info);
            }
        }));
    });
    READING.with(|r| r.set(true));
    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(read));
    READING.with(|r| r.set(false));
    match outcome {
        Ok(result) => result.map_err(|e| e.to_string()),
        Err(panic) => {
            let why = panic
                .downcast_ref::<String>()
                .map(String::as_str)
                .or_else(|| panic.downcast_ref::<&str>().copied())
                .unwrap_or("the reader failed");
            Err(format!("the file is malformed ({why})"))
        }
    }
}

/// Where a URDF's mesh `filename` is: a path relative to the URDF's folder `base`, an
/// absolute path, a `file://` URI, or `package://<name>/<rest>`, looked for in each folder
/// of `packages` (as a folder named `<name>` there, or the folder itself when it is named
/// `<name>`) and then in the folders that hold the URDF, upwards. An unresolved path says
/// what was tried.
pub fn resolve_mesh_path(
    filename: &str,
    base: &Path,
    packages: &[PathBuf],
) -> Result<PathBuf, String> {
    if let Some(rest) = filename.strip_prefix("file://") {
        let path = PathBuf::from(rest);
        return found(&path, filename, "");
    }
    let Some(rest) = filename.strip_prefix("package://") else {
        let path = base.join(filename);
        return found(
            &path,
            filename,
            " (a relative path is read from the URDF's folder)",
        );
    };
    let Some((name, inside)) = rest.split_once('/') else {
        return Err(format!(
            "mesh `{filename}`: a package path is package://<package>/<path>"
        ));
    };
    // A package path stays inside its package.
    let leaves = Path::new(inside).components().any(|c| {
        matches!(
            c,
            std::path::Component::ParentDir
                | std::path::Component::RootDir
                | std::path::Component::Prefix(_)
        )
    });
    if leaves || name.is_empty() || name == ".." || name == "." {
        return Err(format!(
            "mesh `{filename}`: a package path may not leave its package (no `..` or absolute \
             path after package://<package>/)"
        ));
    }
    let mut tried = Vec::new();
    let ancestors = base.ancestors().map(Path::to_path_buf);
    for root in packages.iter().cloned().chain(ancestors) {
        let candidates = [
            Some(root.join(name).join(inside)),
            (root.file_name().is_some_and(|n| n == name)).then(|| root.join(inside)),
        ];
        for candidate in candidates.into_iter().flatten() {
            if candidate.exists() {
                return found(&candidate, filename, "");
            }
            tried.push(candidate.display().to_string());
        }
    }
    Err(format!(
        "mesh `{filename}`: package `{name}` has no such file; tried {} (add the folder that \
         holds `{name}` to the scene's robot.package_path, to `--package-path`, or to \
         ROS_PACKAGE_PATH)",
        tried.join(", ")
    ))
}

/// The folders `package://` paths are looked for in: those of `ROS_PACKAGE_PATH`
/// (colon-separated), in order.
pub fn package_path_from_environment() -> Vec<PathBuf> {
    std::env::var_os("ROS_PACKAGE_PATH")
        .map(|value| {
            std::env::split_paths(&value)
                .filter(|p| !p.as_os_str().is_empty())
                .collect()
        })
        .unwrap_or_default()
}

/// A capsule (segment a–b, radius) that covers every point of `points`: its axis along the
/// points' principal direction through their centre across it, its radius the farthest
/// point from that line, and its segment as short as covering every point allows (a sphere
/// when the points are as wide as long).
pub fn covering_capsule(points: &[Point3<f64>]) -> (Point3<f64>, Point3<f64>, f64) {
    assert!(!points.is_empty(), "a capsule covers at least one point");
    let axis = principal_axis(points);
    let across = |p: &Vector3<f64>| p - axis * axis.dot(p);
    // The line's place across the axis: the middle of the points' extent in the two
    // directions across it.
    let u = axis.cross(&if axis.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    });
    let u = u.normalize();
    let v = axis.cross(&u);
    let span = |d: &Vector3<f64>| {
        points
            .iter()
            .map(|p| d.dot(&p.coords))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), x| {
                (l.min(x), h.max(x))
            })
    };
    let ((u0, u1), (v0, v1)) = (span(&u), span(&v));
    let centre = u * ((u0 + u1) / 2.0) + v * ((v0 + v1) / 2.0);
    let radius = points
        .iter()
        .map(|p| (across(&p.coords) - centre).norm())
        .fold(0.0, f64::max);
    // Each point needs the segment to reach within sqrt(r² − ρ²) of its place along the
    // axis.
    let (mut start, mut end) = (f64::INFINITY, f64::NEG_INFINITY);
    for p in points {
        let t = axis.dot(&p.coords);
        let rho = (across(&p.coords) - centre).norm();
        let reach = (radius * radius - rho * rho).max(0.0).sqrt();
        start = start.min(t + reach);
        end = end.max(t - reach);
    }
    if start <= end {
        return (
            Point3::from(centre + axis * start),
            Point3::from(centre + axis * end),
            radius,
        );
    }
    // As wide as long: a sphere about the middle, as large as the farthest point needs.
    let middle = centre + axis * ((start + end) / 2.0);
    let radius = points
        .iter()
        .map(|p| (p.coords - middle).norm())
        .fold(0.0, f64::max);
    (Point3::from(middle), Point3::from(middle), radius)
}

/// Capsules that together cover every vertex of a mesh (`points`, `triangles`): one
/// [`covering_capsule`], or, for a long or bent mesh, the mesh cut across one of its
/// principal axes into 2 to `max_parts` slabs of equal length, each covered by its own
/// capsule (the axis and count of least total volume). A cut
/// keeps the points where the mesh's edges cross it in both slabs, so the capsules also meet
/// along every edge. More capsules are taken only where each added one makes the total
/// volume at least a fifth smaller.
pub fn covering_capsules(
    points: &[Point3<f64>],
    triangles: &[[u32; 3]],
    max_parts: usize,
) -> Vec<(Point3<f64>, Point3<f64>, f64)> {
    let volume = |parts: &[(Point3<f64>, Point3<f64>, f64)]| -> f64 {
        parts
            .iter()
            .map(|(a, b, r)| capsule_volume((b - a).norm(), *r))
            .sum()
    };
    let mut best = vec![covering_capsule(points)];
    let mut best_volume = volume(&best);
    if points.len() < 8 {
        return best;
    }
    let axes = principal_axes(points);
    for (axis, parts) in axes
        .iter()
        .flat_map(|axis| (2..=max_parts).map(move |parts| (axis, parts)))
    {
        let along: Vec<f64> = points.iter().map(|p| axis.dot(&p.coords)).collect();
        let (low, high) = along
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &t| {
                (l.min(t), h.max(t))
            });
        let cuts: Vec<f64> = (1..parts)
            .map(|i| low + (high - low) * i as f64 / parts as f64)
            .collect();
        let slab = |t: f64| cuts.iter().filter(|&&c| t > c).count();
        let mut slabs: Vec<Vec<Point3<f64>>> = vec![Vec::new(); parts];
        for (p, &t) in points.iter().zip(&along) {
            slabs[slab(t)].push(*p);
        }
        for triangle in triangles {
            for e in 0..3 {
                let (i, j) = (triangle[e] as usize, triangle[(e + 1) % 3] as usize);
                let (ti, tj) = (along[i], along[j]);
                for (k, &c) in cuts.iter().enumerate() {
                    if (ti - c) * (tj - c) < 0.0 {
                        let crossing = points[i] + (points[j] - points[i]) * ((c - ti) / (tj - ti));
                        slabs[k].push(crossing);
                        slabs[k + 1].push(crossing);
                    }
                }
            }
        }
        if slabs.iter().any(Vec::is_empty) {
            continue;
        }
        let candidate: Vec<_> = slabs.iter().map(|s| covering_capsule(s)).collect();
        let candidate_volume = volume(&candidate);
        // Each capsule beyond the first must have paid for itself.
        let needed = 0.8_f64.powi(candidate.len() as i32 - best.len() as i32);
        if candidate.len() > best.len() && candidate_volume < needed * best_volume
            || candidate.len() <= best.len() && candidate_volume < best_volume
        {
            best = candidate;
            best_volume = candidate_volume;
        }
    }
    best
}

/// The eigen decomposition of the points' covariance.
fn covariance_eigen(points: &[Point3<f64>]) -> SymmetricEigen<f64, nalgebra::U3> {
    let n = points.len() as f64;
    let mean = points.iter().map(|p| p.coords).sum::<Vector3<f64>>() / n;
    let mut covariance = Matrix3::zeros();
    for p in points {
        let d = p.coords - mean;
        covariance += d * d.transpose();
    }
    SymmetricEigen::new(covariance / n)
}

/// The points' principal direction: the eigenvector of their covariance with the largest
/// eigenvalue (unit length).
fn principal_axis(points: &[Point3<f64>]) -> Vector3<f64> {
    let eigen = covariance_eigen(points);
    eigen
        .eigenvectors
        .column(eigen.eigenvalues.imax())
        .normalize()
}

/// The three principal directions, the longest first.
fn principal_axes(points: &[Point3<f64>]) -> Vec<Vector3<f64>> {
    let eigen = covariance_eigen(points);
    let mut order = [0, 1, 2];
    order.sort_by(|&i, &j| eigen.eigenvalues[j].total_cmp(&eigen.eigenvalues[i]));
    order
        .iter()
        .map(|&i| eigen.eigenvectors.column(i).normalize())
        .collect()
}

/// The volume of a capsule of core length `length` and `radius`.
pub fn capsule_volume(length: f64, radius: f64) -> f64 {
    std::f64::consts::PI * radius * radius * (length + 4.0 / 3.0 * radius)
}
