//! One physics step of the iiwa14: alone, and in a cell with a floor, a walking and
//! reaching person and two boxes (contacts, distances and self-collision on).

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::DVector;
use workcell_scene::parse_scene;
use workcell_sim::Simulation;

const ARM: &str = r#"
[scene]
name = "bench"
duration = 1000.0
floor = false

[robot]
model = "iiwa14"
q = [0.3, 0.6, 0.0, -1.2, 0.0, 0.8, 0.0]
"#;

const CELL: &str = r#"
[[obstacle]]
name = "box_a"
shape = "box"
half_extents = [0.2, 0.2, 0.2]
position = [0.7, 0.3, 0.2]

[[obstacle]]
name = "box_b"
shape = "box"
half_extents = [0.15, 0.25, 0.1]
[obstacle.motion]
waypoints = [{ t = 0.0, position = [0.5, -0.6, 0.5] }, { t = 2.0, position = [0.5, -0.3, 0.5] }]
after = "back_and_forth"

[[person]]
name = "worker"
position = [1.4, 0.0]
heading_deg = 180.0
[person.walk]
waypoints = [[1.1, 0.0]]
speed = 0.5
[[person.reach]]
t = 1.0
point = [0.6, 0.0, 1.0]
"#;

fn simulation(text: &str) -> Simulation {
    let scene = parse_scene(text, std::path::Path::new("bench.toml")).expect("bench scene");
    Simulation::new(&scene)
}

fn bench(c: &mut Criterion) {
    for (name, text) in [
        ("step/iiwa14 alone", ARM.to_string()),
        (
            "step/iiwa14 + floor + person + 2 boxes",
            ARM.replace("floor = false", "floor = true") + CELL,
        ),
    ] {
        let mut sim = simulation(&text);
        let model = sim.model().clone();
        let mut data = workcell_model::Data::new(&model);
        let mut tau = DVector::zeros(model.dof());
        model.gravity_torques(&mut data, sim.q(), &mut tau);
        c.bench_function(name, |b| {
            b.iter(|| sim.step(&tau).expect("finite torques"));
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
