//! The renderer against analytic geometry, and the noise model against its formula.

use nalgebra::{Point3, Rotation3, Translation3, Vector3};
use workcell_model::Pose;
use workcell_scene::{Intrinsics, NoiseSettings, ObjectId, PosedShape, Shape, Snapshot};
use workcell_sensor::{CameraModel, DepthSensor, axial_sigma, render_ideal};

/// A camera at the origin looking along world +x (optical z), with world z up (optical −y).
fn camera() -> CameraModel {
    let rotation = Rotation3::from_matrix_unchecked(nalgebra::Matrix3::new(
        0.0, 0.0, 1.0, //
        -1.0, 0.0, 0.0, //
        0.0, -1.0, 0.0,
    ));
    CameraModel::new(
        Intrinsics::KINECT_V2,
        Pose::from_parts(Translation3::identity(), rotation),
        (0.5, 4.5),
    )
}

fn shape(object: ObjectId, shape: Shape, pose: Pose) -> PosedShape {
    PosedShape {
        object,
        shape,
        pose,
        colour: [0.8, 0.2, 0.2],
        reflectivity: 0.8,
    }
}

/// A wall (thin box) whose front face passes through (x, 0, 0), turned by `angle` about z.
fn wall(x: f64, angle: f64) -> PosedShape {
    let rotation = Rotation3::from_axis_angle(&Vector3::z_axis(), angle);
    let centre = Vector3::new(x, 0.0, 0.0) + rotation * Vector3::new(0.05, 0.0, 0.0);
    shape(
        ObjectId::Obstacle(0),
        Shape::Box {
            half_extents: Vector3::new(0.05, 20.0, 20.0),
        },
        Pose::from_parts(Translation3::from(centre), rotation),
    )
}

fn snapshot(shapes: Vec<PosedShape>) -> Snapshot {
    Snapshot {
        tick: 0,
        shapes,
        meshes: Vec::new(),
    }
}

#[test]
fn a_plane_gives_the_exact_depth_everywhere() {
    let cam = camera();
    for (x, angle) in [(2.0, 0.0), (1.5, 0.5), (3.0, -0.8)] {
        let frame = render_ideal(&cam, &snapshot(vec![wall(x, angle)]), false);
        let n = Vector3::new(angle.cos(), angle.sin(), 0.0); // face normal (inwards)
        let mut checked = 0;
        for v in (0..frame.height).step_by(7) {
            for u in (0..frame.width).step_by(7) {
                // World ray through the pixel: hit where n · p = x·cosθ (the face's plane).
                let d = cam.pose.rotation * cam.ray(u, v);
                let t = x * angle.cos() / n.dot(&d);
                let z = frame.depth[frame.index(u, v)] as f64;
                if t > 0.0 && d.dot(&n) > 0.05 {
                    assert!(
                        (z - t).abs() < 1e-6 * t.max(1.0),
                        "pixel ({u}, {v}): {z} vs {t}"
                    );
                    checked += 1;
                }
            }
        }
        assert!(checked > 4000);
        // Lambertian shading from a light at the camera: the full colour where the wall
        // faces the ray, a quarter of it (ambient) at grazing incidence.
        let i = frame.index(255, 205);
        let cos = frame.cos_incidence[i];
        let expected = [0.8f32, 0.2, 0.2].map(|c| (c * 255.0 * (0.25 + 0.75 * cos)).round() as u8);
        assert_eq!(frame.colour(i), expected, "cos θ = {cos}");
        assert_eq!(frame.colour_image()[i], expected);
    }
}

#[test]
fn a_sphere_has_its_analytic_silhouette_and_depth() {
    let cam = camera();
    let (c, r) = (Vector3::new(2.0, 0.3, -0.2), 0.25);
    let s = snapshot(vec![shape(
        ObjectId::Obstacle(3),
        Shape::Sphere { radius: r },
        Pose::from_parts(Translation3::from(c), Rotation3::identity()),
    )]);
    let frame = render_ideal(&cam, &s, false);
    let centre_cam = cam.pose.inverse_transform_vector(&c);
    for v in 0..frame.height {
        for u in 0..frame.width {
            let d = cam.ray(u, v);
            // Distance from the sphere centre to the ray line decides hit or miss.
            let along = d.dot(&centre_cam) / d.norm_squared();
            let miss = (centre_cam - d * along).norm() - r;
            let i = frame.index(u, v);
            if miss < -1e-9 {
                let b = d.dot(&centre_cam);
                let disc = b * b - d.norm_squared() * (centre_cam.norm_squared() - r * r);
                let t = (b - disc.sqrt()) / d.norm_squared();
                assert!((frame.depth[i] as f64 - t).abs() < 1e-6);
                assert_eq!(frame.label(i), Some(ObjectId::Obstacle(3)));
                // The normal points from the centre through the surface point.
                let expected = (d * t - centre_cam) / r;
                let n = frame.normal(i);
                for k in 0..3 {
                    assert!(
                        (n[k] as f64 - expected[k]).abs() < 1e-5,
                        "{n:?} vs {expected}"
                    );
                }
            } else if miss > 1e-9 {
                assert_eq!(frame.depth[i], 0.0);
                assert_eq!(frame.label(i), None);
            }
        }
    }
}

#[test]
fn from_inside_a_box_the_far_walls_face_the_camera() {
    // A 6 m room centred on the camera: the wall ahead is 3 m away along optical z.
    let cam = camera();
    let room = shape(
        ObjectId::Obstacle(1),
        Shape::Box {
            half_extents: Vector3::new(3.0, 3.0, 3.0),
        },
        Pose::identity(),
    );
    let frame = render_ideal(&cam, &snapshot(vec![room]), false);
    let centre = frame.index(256, 205);
    assert!(
        (frame.depth[centre] - 3.0).abs() < 1e-5,
        "{}",
        frame.depth[centre]
    );
    for i in 0..frame.depth.len() {
        assert_eq!(frame.label(i), Some(ObjectId::Obstacle(1)));
        // Seen from inside, every wall faces the camera: a reading, never a grazing zero.
        assert!(
            frame.cos_incidence[i] > 0.5,
            "pixel {i}: {}",
            frame.cos_incidence[i]
        );
        let n = frame.normal(i);
        let d = cam.ray(i % frame.width, i / frame.width);
        assert!(n[0] as f64 * d.x + n[1] as f64 * d.y + n[2] as f64 * d.z < 0.0);
    }
}

#[test]
fn a_box_in_front_hides_the_robot_behind_it() {
    let cam = camera();
    let robot = shape(
        ObjectId::Robot(workcell_model::BodyId(3)),
        Shape::Capsule {
            a: Point3::new(0.0, 0.0, -0.5),
            b: Point3::new(0.0, 0.0, 0.5),
            radius: 0.1,
        },
        Pose::translation(3.0, 0.0, 0.0),
    );
    let screen = shape(
        ObjectId::Obstacle(0),
        Shape::Box {
            half_extents: Vector3::new(0.05, 0.5, 0.8),
        },
        Pose::translation(1.5, 0.0, 0.0),
    );
    let alone = render_ideal(&cam, &snapshot(vec![robot]), false);
    let seen = alone.labels().filter(|l| *l == Some(robot.object)).count();
    assert!(seen > 500, "the robot alone covers {seen} pixels");
    let hidden = render_ideal(&cam, &snapshot(vec![robot, screen]), true);
    assert_eq!(
        hidden.labels().filter(|l| *l == Some(robot.object)).count(),
        0
    );
}

fn quiet() -> NoiseSettings {
    NoiseSettings {
        axial: false,
        lateral_mm: 0.0,
        flying_pixels: false,
        edge_filter: false,
        edge_threshold_m: 0.05,
        offset_m: 0.0,
        pixel_dropout: 0.0,
        frame_drop: 0.0,
        grazing_limit_deg: 89.0,
        min_reflectivity: 0.0,
        quantize: false,
    }
}

fn sensor(noise: NoiseSettings, seed: u64) -> DepthSensor {
    DepthSensor {
        camera: camera(),
        noise,
        seed,
        parallel: true,
    }
}

#[test]
fn axial_noise_has_the_documented_spread() {
    let noise = NoiseSettings {
        axial: true,
        ..quiet()
    };
    for (x, angle) in [
        (1.0, 0.0),
        (2.0, 0.0),
        (3.0, 0.0),
        (4.0, 0.0),
        (2.0, 60f64.to_radians()),
    ] {
        let s = snapshot(vec![wall(x, angle)]);
        let ideal = render_ideal(&camera(), &s, true);
        let noisy = sensor(noise, 1).capture(&s, 0).unwrap();
        // Pixels near the image centre, where z and θ hardly change.
        let (mut sum, mut count, mut sigma) = (0.0, 0usize, 0.0);
        for v in 162..262 {
            for u in 206..306 {
                let i = ideal.index(u, v);
                let e = noisy.depth[i] as f64 - ideal.depth[i] as f64;
                sum += e * e;
                sigma += axial_sigma(ideal.depth[i] as f64, ideal.incidence(i) as f64).powi(2);
                count += 1;
            }
        }
        let (measured, expected) = ((sum / count as f64).sqrt(), (sigma / count as f64).sqrt());
        assert!(
            (measured / expected - 1.0).abs() < 0.1,
            "wall at {x} m, {angle} rad: σ {measured} vs {expected}"
        );
    }
    // The formula itself: about 1.3, 1.7, 2.7 and 4.3 mm head-on, 8.8 mm at 75° and 2 m.
    for (z, theta, mm) in [
        (1.0, 0.0, 1.3),
        (2.0, 0.0, 1.7),
        (3.0, 0.0, 2.7),
        (4.0, 0.0, 4.3),
        (2.0, 75f64.to_radians(), 8.8),
    ] {
        assert!(
            (axial_sigma(z, theta) * 1e3 - mm).abs() < 0.06,
            "σ({z}, {theta})"
        );
    }
}

#[test]
fn lateral_noise_moves_each_ray_by_the_documented_spread() {
    // On a plane turned about the vertical, a ray moved by δ (normalised image units)
    // reads the depth ∂z/∂x·δx + ∂z/∂y·δy further on, with δ ~ N(0, (lateral / z)²) per
    // axis. The gradient comes from the ideal frame's neighbours.
    let lateral_mm = 1.5;
    let noise = NoiseSettings {
        lateral_mm,
        ..quiet()
    };
    let cam = camera();
    let (fx, fy) = (cam.intrinsics.fx, cam.intrinsics.fy);
    for (x, angle) in [(1.5, 50f64.to_radians()), (2.0, -40f64.to_radians())] {
        let s = snapshot(vec![wall(x, angle)]);
        let ideal = render_ideal(&cam, &s, true);
        let (mut measured, mut expected, mut count) = (0.0, 0.0, 0usize);
        for frame in 0..4 {
            let noisy = sensor(noise, 5).capture(&s, frame).unwrap();
            for v in 112..312 {
                for u in 156..356 {
                    let z = |u: usize, v: usize| ideal.depth[ideal.index(u, v)] as f64;
                    let dz_dx = (z(u + 1, v) - z(u - 1, v)) * fx / 2.0;
                    let dz_dy = (z(u, v + 1) - z(u, v - 1)) * fy / 2.0;
                    let sigma = lateral_mm * 1e-3 / z(u, v);
                    let e = noisy.depth[ideal.index(u, v)] as f64 - z(u, v);
                    measured += e * e;
                    expected += (dz_dx * dz_dx + dz_dy * dz_dy) * sigma * sigma;
                    count += 1;
                }
            }
        }
        let (measured, expected) = (
            (measured / count as f64).sqrt(),
            (expected / count as f64).sqrt(),
        );
        assert!(
            (measured / expected - 1.0).abs() < 0.1,
            "wall at {x} m, {angle} rad: σ {measured} vs {expected}"
        );
    }
}

#[test]
fn dropout_strikes_the_documented_share_of_pixels_independently() {
    let p = 0.05;
    let noise = NoiseSettings {
        pixel_dropout: p,
        ..quiet()
    };
    let s = snapshot(vec![wall(2.0, 0.3)]);
    let frame = sensor(noise, 9).capture(&s, 2).unwrap();
    let (w, h) = (frame.width, frame.height);
    let silent = |u: usize, v: usize| frame.depth[frame.index(u, v)] == 0.0;
    let n = (w * h) as f64;
    let share = frame.depth.iter().filter(|&&z| z == 0.0).count() as f64 / n;
    // Three standard deviations of a binomial share.
    let tolerance = 3.0 * (p * (1.0 - p) / n).sqrt();
    assert!(
        (share - p).abs() < tolerance,
        "{share} of the pixels dropped, not {p}"
    );
    // Neighbours drop out together as often as chance says (p²).
    let pairs = (0..h)
        .flat_map(|v| (0..w - 1).map(move |u| (u, v)))
        .filter(|&(u, v)| silent(u, v) && silent(u + 1, v))
        .count() as f64
        / (h * (w - 1)) as f64;
    assert!(
        (pairs / (p * p) - 1.0).abs() < 0.15,
        "{pairs} of neighbour pairs, not {}",
        p * p
    );
}

#[test]
fn flying_pixels_strike_half_the_pixels_at_a_depth_jump() {
    let post = shape(
        ObjectId::Obstacle(1),
        Shape::Box {
            half_extents: Vector3::new(0.1, 0.4, 0.4),
        },
        Pose::translation(1.5, 0.0, 0.0),
    );
    let s = snapshot(vec![post, wall(3.0, 0.0)]);
    let ideal = render_ideal(&camera(), &s, true);
    let (w, h) = (ideal.width, ideal.height);
    let flying = NoiseSettings {
        flying_pixels: true,
        ..quiet()
    };
    let (mut edges, mut mixed) = (0usize, 0usize);
    for frame in 0..8 {
        let noisy = sensor(flying, 4).capture(&s, frame).unwrap();
        for v in 1..h - 1 {
            for u in 1..w - 1 {
                let z = ideal.depth[ideal.index(u, v)];
                let jumps = [(u - 1, v), (u + 1, v), (u, v - 1), (u, v + 1)]
                    .iter()
                    .any(|&(a, b)| (ideal.depth[ideal.index(a, b)] - z).abs() > 0.05);
                if jumps {
                    edges += 1;
                    mixed += usize::from(noisy.depth[ideal.index(u, v)] != z);
                }
            }
        }
    }
    let share = mixed as f64 / edges as f64;
    let tolerance = 3.0 * (0.25 / edges as f64).sqrt();
    assert!(edges > 1000, "{edges} edge pixels");
    assert!(
        (share - 0.5).abs() < tolerance,
        "{share} of {edges} edge pixels mixed"
    );
}

#[test]
fn cut_offs_drop_far_grazing_and_dark_surfaces() {
    let s = snapshot(vec![wall(5.0, 0.0)]);
    let far = sensor(quiet(), 1).capture(&s, 0).unwrap();
    assert!(
        far.depth.iter().all(|&z| z == 0.0),
        "beyond 4.5 m there is no reading"
    );
    // Shapes wholly beyond the range are not even rendered.
    assert!(far.labels().all(|l| l.is_none()));
    let steep = snapshot(vec![wall(2.0, 80f64.to_radians())]);
    let noise = NoiseSettings {
        grazing_limit_deg: 80.0,
        ..quiet()
    };
    let frame = sensor(noise, 1).capture(&steep, 0).unwrap();
    for (i, z) in frame.depth.iter().enumerate() {
        if frame.incidence(i) > 80f32.to_radians() {
            assert_eq!(*z, 0.0);
        }
    }
    let mut dark = wall(2.0, 0.0);
    dark.reflectivity = 0.02;
    let noise = NoiseSettings {
        min_reflectivity: 0.05,
        ..quiet()
    };
    let frame = sensor(noise, 1).capture(&snapshot(vec![dark]), 0).unwrap();
    assert!(frame.depth.iter().all(|&z| z == 0.0));
}

#[test]
fn flying_pixels_appear_at_edges_and_the_edge_filter_removes_them() {
    let post = shape(
        ObjectId::Obstacle(1),
        Shape::Box {
            half_extents: Vector3::new(0.1, 0.2, 0.4),
        },
        Pose::translation(1.5, 0.0, 0.0),
    );
    let s = snapshot(vec![post, wall(3.0, 0.0)]);
    // Depths well between the post (≤ 1.5 m) and the wall (3 m) are mixed pixels.
    let mixed = |z: &f32| *z > 1.6 && *z < 2.9;
    let flying = NoiseSettings {
        flying_pixels: true,
        ..quiet()
    };
    let frame = sensor(flying, 3).capture(&s, 0).unwrap();
    let count = frame.depth.iter().filter(|z| mixed(z)).count();
    assert!(count > 100, "{count} mixed pixels along the post's outline");
    let filtered = NoiseSettings {
        edge_filter: true,
        ..flying
    };
    let frame = sensor(filtered, 3).capture(&s, 0).unwrap();
    assert_eq!(frame.depth.iter().filter(|z| mixed(z)).count(), 0);
}

/// A floor 1.5 m below the camera running out to the range limit at a grazing angle, and a
/// post in front of a wall just inside the range (4.47 m).
fn floor_post_and_far_wall() -> Snapshot {
    let floor = shape(
        ObjectId::Floor,
        Shape::Box {
            half_extents: Vector3::new(20.0, 20.0, 0.05),
        },
        Pose::translation(0.0, 0.0, -1.55),
    );
    let post = shape(
        ObjectId::Obstacle(1),
        Shape::Box {
            half_extents: Vector3::new(0.1, 0.2, 0.6),
        },
        Pose::translation(1.5, 0.0, -0.9),
    );
    snapshot(vec![floor, post, wall(4.47, 0.0)])
}

#[test]
fn the_pixels_noise_may_silence_are_foretold_from_the_ideal_frame() {
    // A floor 1.5 m below the camera running out to the range limit at a grazing angle, a
    // post in front of a wall just inside the range (4.47 m): the readings the noise drops
    // are at the wall, on the far floor and along the post's outline.
    let s = floor_post_and_far_wall();
    let noise = NoiseSettings {
        edge_filter: true,
        ..NoiseSettings::default()
    };
    let ideal = sensor(noise.without_noise(), 0).capture(&s, 0).unwrap();
    let noisy = sensor(noise, 5);
    let foretold = noisy.may_fall_silent(&ideal, 4.0);
    let (mut silenced, mut missed) = (0, 0);
    for frame in 0..10 {
        let f = noisy.capture(&s, frame).unwrap();
        for (i, (&z, &expected)) in f.depth.iter().zip(&ideal.depth).enumerate() {
            if expected > 0.0 && z == 0.0 {
                silenced += 1;
                missed += usize::from(!foretold[i]);
            }
        }
    }
    assert!(
        silenced > 10_000,
        "{silenced} readings dropped by the noise"
    );
    assert!(
        missed * 1000 <= silenced,
        "{missed} of {silenced} dropped readings not foretold"
    );
    // Most of what the camera reads is reliable: the near floor and the post's face.
    let readings = ideal.depth.iter().filter(|&&z| z > 0.0).count();
    let marked = foretold.iter().filter(|&&m| m).count();
    assert!(
        marked * 2 < readings,
        "{marked} of {readings} pixels marked"
    );
    let near_floor = ideal.index(256, 420);
    let post_face = ideal.index(256, 300);
    assert!(ideal.depth[near_floor] > 0.0 && !foretold[near_floor]);
    assert!(ideal.depth[post_face] > 0.0 && !foretold[post_face]);
}

/// [`DepthSensor::may_fall_silent`] as its documentation reads, pixel by pixel over each
/// whole neighbourhood.
fn silenced_by_definition(
    sensor: &DepthSensor,
    ideal: &workcell_sensor::Frame,
    sigmas: f64,
) -> Vec<bool> {
    let (w, h) = (ideal.width, ideal.height);
    let noise = &sensor.noise;
    let (near, far) = sensor.camera.range;
    let jitter = if noise.lateral_mm > 0.0 { 2 } else { 0 };
    let reach = if noise.edge_filter {
        1 + jitter + usize::from(noise.flying_pixels)
    } else {
        jitter
    };
    let spread = |i: usize| {
        let z = ideal.depth[i] as f64;
        if z > 0.0 && noise.axial {
            sigmas * axial_sigma(z, ideal.incidence(i) as f64)
        } else {
            0.0
        }
    };
    (0..w * h)
        .map(|i| {
            let z = ideal.depth[i] as f64;
            if z <= 0.0 {
                return false;
            }
            let s = spread(i);
            if z + noise.offset_m + s >= far || z + noise.offset_m - s <= near {
                return true;
            }
            let (u, v) = (i % w, i / w);
            (v.saturating_sub(reach)..(v + reach + 1).min(h)).any(|r| {
                (u.saturating_sub(reach)..(u + reach + 1).min(w)).any(|c| {
                    let j = r * w + c;
                    let n = ideal.depth[j] as f64;
                    if n <= 0.0 {
                        return r.abs_diff(v).max(c.abs_diff(u)) <= jitter
                            || (noise.edge_filter && ideal.label(j).is_some());
                    }
                    noise.edge_filter && (n - z).abs() + s.hypot(spread(j)) > noise.edge_threshold_m
                })
            })
        })
        .collect()
}

#[test]
fn the_silenced_pixels_are_those_the_definition_gives() {
    // Edges, the range limit, a grazing floor and a post: every case of the definition.
    let s = floor_post_and_far_wall();
    for (edge_filter, lateral_mm, flying_pixels) in
        [(true, 1.6, true), (true, 0.0, false), (false, 1.6, false)]
    {
        let noise = NoiseSettings {
            edge_filter,
            lateral_mm,
            flying_pixels,
            ..NoiseSettings::default()
        };
        let ideal = sensor(noise.without_noise(), 0).capture(&s, 0).unwrap();
        let noisy = sensor(noise, 5);
        for sigmas in [1.0, 4.0] {
            assert_eq!(
                noisy.may_fall_silent(&ideal, sigmas),
                silenced_by_definition(&noisy, &ideal, sigmas),
                "edge filter {edge_filter}, lateral {lateral_mm}, flying {flying_pixels}, {sigmas} σ"
            );
        }
    }
}

#[test]
fn frames_depend_on_the_seed_and_not_on_threads() {
    let s = snapshot(vec![
        wall(3.0, 0.3),
        shape(
            ObjectId::Obstacle(2),
            Shape::Sphere { radius: 0.3 },
            Pose::translation(2.0, 0.2, 0.1),
        ),
    ]);
    let noise = NoiseSettings {
        pixel_dropout: 0.01,
        edge_filter: true,
        quantize: true,
        ..NoiseSettings::default()
    };
    let mut one = sensor(noise, 9);
    one.parallel = false;
    let two = sensor(noise, 9);
    let a = one.capture(&s, 4).unwrap();
    let b = two.capture(&s, 4).unwrap();
    assert!(a == b, "one and two threads differ");
    let c = sensor(noise, 10).capture(&s, 4).unwrap();
    assert!(a.depth != c.depth, "another seed gives other noise");
    let d = two.capture(&s, 5).unwrap();
    assert!(a.depth != d.depth, "another frame gives other noise");
    // Quantised to whole millimetres.
    assert!(
        a.depth
            .iter()
            .all(|z| ((z * 1000.0).round() - z * 1000.0).abs() < 1e-3)
    );
}

#[test]
fn projection_and_back_projection_are_inverse() {
    let mut intrinsics = Intrinsics::KINECT_V2;
    intrinsics.distortion = [0.0905474, -0.26819, 0.0950862];
    let cam = CameraModel::new(intrinsics, camera().pose, (0.5, 4.5));
    for (u, v, z) in [(10.5, 20.25, 1.0), (255.0, 212.0, 2.5), (500.0, 410.0, 4.0)] {
        let p = cam.back_project(u, v, z);
        let (u2, v2, z2) = cam.project(&p).unwrap();
        assert!((u2 - u).abs() < 1e-9 && (v2 - v).abs() < 1e-9 && (z2 - z).abs() < 1e-12);
    }
}

#[test]
fn a_pixel_back_projects_from_the_ray_table_to_the_same_point() {
    let mut distorted = Intrinsics::KINECT_V2;
    distorted.distortion = [0.0905474, -0.26819, 0.0950862];
    for intrinsics in [Intrinsics::KINECT_V2, distorted] {
        let cam = CameraModel::new(intrinsics, camera().pose, (0.5, 4.5));
        for (u, v, z) in [
            (0, 0, 0.7),
            (13, 400, 1.9),
            (255, 212, 2.5),
            (511, 423, 4.4),
        ] {
            assert_eq!(
                cam.back_project_pixel(u, v, z),
                cam.back_project(u as f64, v as f64, z),
                "pixel ({u}, {v})"
            );
        }
    }
}

#[test]
fn depth_images_are_written_as_16_bit_millimetre_pngs() {
    let frame = render_ideal(&camera(), &snapshot(vec![wall(2.0, 0.3)]), true);
    let png = frame.depth_png().unwrap();
    let back = image::load_from_memory_with_format(&png, image::ImageFormat::Png)
        .unwrap()
        .into_luma16();
    assert_eq!(
        (back.width() as usize, back.height() as usize),
        (frame.width, frame.height)
    );
    assert_eq!(back.into_raw(), frame.depth_mm());
}

/// The cube [-h, h]³ as a triangle mesh, counter-clockwise seen from outside.
fn cube_mesh(h: f64) -> workcell_model::TriangleMesh {
    workcell_model::TriangleMesh::cuboid(Point3::new(-h, -h, -h), Point3::new(h, h, h))
}

#[test]
fn a_mesh_cube_renders_as_the_box_primitive_at_every_pixel() {
    let cam = camera();
    // Turned about two axes so that three faces show, at 1.6 m.
    let pose = Pose::from_parts(
        Translation3::new(1.6, 0.1, -0.05),
        Rotation3::from_euler_angles(0.4, 0.3, 0.7),
    );
    let h = 0.25;
    let primitive = render_ideal(
        &cam,
        &snapshot(vec![shape(
            ObjectId::Robot(workcell_model::BodyId(1)),
            Shape::Box {
                half_extents: Vector3::repeat(h),
            },
            pose,
        )]),
        false,
    );
    let mesh = Snapshot {
        tick: 0,
        shapes: Vec::new(),
        meshes: vec![workcell_scene::PosedMesh {
            object: ObjectId::Robot(workcell_model::BodyId(1)),
            mesh: std::sync::Arc::new(cube_mesh(h)),
            pose,
            colour: [0.8, 0.2, 0.2],
            reflectivity: 0.8,
        }],
    };
    let meshed = render_ideal(&cam, &mesh, false);
    let mut seen = 0;
    for i in 0..primitive.depth.len() {
        let (a, b) = (primitive.depth[i], meshed.depth[i]);
        assert!(
            (a - b).abs() <= 1e-6 * a.max(1.0),
            "pixel {i}: box {a} m, mesh {b} m"
        );
        assert_eq!(primitive.label(i), meshed.label(i), "pixel {i}");
        assert!(
            (primitive.incidence(i) - meshed.incidence(i)).abs() < 1e-5,
            "pixel {i}"
        );
        seen += usize::from(a > 0.0);
    }
    assert!(seen > 10_000, "the cube covers {seen} pixels");

    // Through the whole noise model (jittered rays, flying pixels, axial noise) the two give
    // the same frame: the same surfaces, so the same draws.
    let noisy = sensor(NoiseSettings::default(), 5);
    let (a, b) = (
        noisy
            .capture(
                &snapshot(vec![shape(
                    ObjectId::Robot(workcell_model::BodyId(1)),
                    Shape::Box {
                        half_extents: Vector3::repeat(h),
                    },
                    pose,
                )]),
                3,
            )
            .unwrap(),
        noisy.capture(&mesh, 3).unwrap(),
    );
    let differing = a
        .depth
        .iter()
        .zip(&b.depth)
        .filter(|(x, y)| (**x - **y).abs() > 1e-5)
        .count();
    assert!(differing <= 10, "{differing} pixels differ with noise");
}

/// A sphere of radius `r` as a latitude–longitude triangle mesh (vertices on the sphere),
/// counter-clockwise seen from outside.
fn sphere_mesh(r: f64, rings: u32, sectors: u32) -> workcell_model::TriangleMesh {
    use std::f64::consts::PI;
    let mut vertices = vec![Point3::new(0.0, 0.0, r), Point3::new(0.0, 0.0, -r)];
    for i in 1..rings {
        let polar = PI * i as f64 / rings as f64;
        for j in 0..sectors {
            let azimuth = 2.0 * PI * j as f64 / sectors as f64;
            vertices.push(Point3::new(
                r * polar.sin() * azimuth.cos(),
                r * polar.sin() * azimuth.sin(),
                r * polar.cos(),
            ));
        }
    }
    let at = |i: u32, j: u32| 2 + (i - 1) * sectors + j % sectors;
    let mut triangles = Vec::new();
    for j in 0..sectors {
        triangles.push([0, at(1, j), at(1, j + 1)]);
        triangles.push([1, at(rings - 1, j + 1), at(rings - 1, j)]);
        for i in 1..rings - 1 {
            let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
            triangles.push([a, b, c]);
            triangles.push([a, c, d]);
        }
    }
    workcell_model::TriangleMesh {
        vertices,
        triangles,
    }
}

#[test]
fn a_fine_mesh_renders_the_same_on_any_thread_count_and_close_to_its_sphere() {
    let cam = camera();
    let (r, centre) = (0.3, Pose::translation(1.5, 0.1, 0.05));
    // 16 000 triangles, each a few pixels: prepared in parallel jobs when threads allow.
    let mesh = sphere_mesh(r, 64, 128);
    assert!(mesh.triangles.len() > 16_000);
    let meshed = Snapshot {
        tick: 0,
        shapes: vec![wall(3.0, 0.2)],
        meshes: vec![workcell_scene::PosedMesh {
            object: ObjectId::Obstacle(1),
            mesh: std::sync::Arc::new(mesh),
            pose: centre,
            colour: [0.8, 0.2, 0.2],
            reflectivity: 0.8,
        }],
    };
    let serial = render_ideal(&cam, &meshed, false);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let parallel = pool.install(|| render_ideal(&cam, &meshed, true));
    assert!(serial == parallel, "one and two threads differ");
    let noise = NoiseSettings::default();
    let mut one = sensor(noise, 4);
    one.parallel = false;
    let two = sensor(noise, 4);
    let (a, b) = (
        one.capture(&meshed, 2).unwrap(),
        pool.install(|| two.capture(&meshed, 2).unwrap()),
    );
    assert!(a == b, "noisy frames differ between one and two threads");

    // Against the true sphere: the mesh's chords lie inside it, by at most the sagitta of
    // a cell's diagonal, r (1 − cos(δ/2)) with δ ≤ π/64 · √2 (about 0.15 mm here),
    // lengthened along a ray by 1 / cos(incidence).
    let sphere = render_ideal(
        &cam,
        &snapshot(vec![
            wall(3.0, 0.2),
            shape(ObjectId::Obstacle(1), Shape::Sphere { radius: r }, centre),
        ]),
        false,
    );
    let sagitta = r * (1.0 - (std::f64::consts::PI / 64.0 * 2f64.sqrt() / 2.0).cos());
    let mut compared = 0;
    for i in 0..sphere.depth.len() {
        if sphere.label(i) != Some(ObjectId::Obstacle(1)) || sphere.incidence(i) > 1.2 {
            continue;
        }
        assert_eq!(serial.label(i), sphere.label(i), "pixel {i}");
        let (exact, meshed) = (sphere.depth[i] as f64, serial.depth[i] as f64);
        let allowed = sagitta / (sphere.incidence(i) as f64).cos() + 1e-6;
        assert!(
            meshed >= exact - 1e-6 && meshed <= exact + allowed,
            "pixel {i}: sphere {exact} m, mesh {meshed} m (allowed {allowed})"
        );
        compared += 1;
    }
    assert!(compared > 10_000, "{compared} pixels compared");
}

/// `mesh` cut into pieces of at most `size` triangles, each with every vertex.
fn pieces(mesh: &workcell_model::TriangleMesh, size: usize) -> Vec<workcell_model::TriangleMesh> {
    mesh.triangles
        .chunks(size)
        .map(|chunk| workcell_model::TriangleMesh {
            vertices: mesh.vertices.clone(),
            triangles: chunk.to_vec(),
        })
        .collect()
}

fn posed_meshes(meshes: Vec<workcell_model::TriangleMesh>, pose: Pose) -> Snapshot {
    Snapshot {
        tick: 0,
        shapes: vec![wall(6.0, 0.2)],
        meshes: meshes
            .into_iter()
            .map(|mesh| workcell_scene::PosedMesh {
                object: ObjectId::Obstacle(1),
                mesh: std::sync::Arc::new(mesh),
                pose,
                colour: [0.8, 0.2, 0.2],
                reflectivity: 0.8,
            })
            .collect(),
    }
}

#[test]
fn a_mesh_finer_than_its_pixels_is_cast_through_its_tree_to_the_same_frame() {
    let cam = camera();
    // 102 000 triangles, a fraction of a pixel each at 4 m: one primitive, cast through the
    // mesh's tree. The same triangles in pieces of 30 000 are cast a triangle at a time.
    let mesh = sphere_mesh(0.3, 160, 320);
    assert!(mesh.triangles.len() > 100_000);
    let far = Pose::translation(4.0, 0.2, -0.1);
    let whole = posed_meshes(vec![mesh.clone()], far);
    let split = posed_meshes(pieces(&mesh, 30_000), far);
    let tree = render_ideal(&cam, &whole, false);
    let triangles = render_ideal(&cam, &split, false);
    assert!(tree.primitive_count() < 10, "{}", tree.primitive_count());
    assert!(
        triangles.primitive_count() > 1_000,
        "{}",
        triangles.primitive_count()
    );
    let (mut seen, mut differ) = (0, 0);
    for i in 0..tree.depth.len() {
        if tree.label(i) != triangles.label(i) {
            // Only where a ray grazes an edge of the outline.
            differ += 1;
            continue;
        }
        if tree.label(i) != Some(ObjectId::Obstacle(1)) {
            continue;
        }
        seen += 1;
        let (a, b) = (tree.depth[i], triangles.depth[i]);
        assert!(
            (a - b).abs() <= 1e-5,
            "pixel {i}: tree {a} m, triangles {b} m"
        );
        let (na, nb) = (tree.normal(i), triangles.normal(i));
        let dot: f32 = (0..3).map(|k| na[k] * nb[k]).sum();
        assert!(dot > 0.999_99, "pixel {i}: normals {na:?} and {nb:?}");
        assert!((tree.incidence(i) - triangles.incidence(i)).abs() < 1e-4);
    }
    assert!(seen > 1_500, "{seen} pixels of the sphere");
    assert!(differ <= seen / 100, "{differ} of {seen} pixels differ");

    // The same frame, noisy too, on one thread or two.
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    assert!(tree == pool.install(|| render_ideal(&cam, &whole, true)));
    let mut one = sensor(NoiseSettings::default(), 9);
    one.parallel = false;
    let two = sensor(NoiseSettings::default(), 9);
    let (a, b) = (
        one.capture(&whole, 3).unwrap(),
        pool.install(|| two.capture(&whole, 3).unwrap()),
    );
    assert!(a == b, "noisy frames differ between one and two threads");

    // Close up, its triangles cover pixels: cast a triangle at a time again.
    let near = render_ideal(
        &cam,
        &posed_meshes(vec![mesh], Pose::translation(0.9, 0.0, 0.0)),
        false,
    );
    assert!(
        near.primitive_count() > 10_000,
        "{}",
        near.primitive_count()
    );
}
