//! The viewer's layout of a recording: the cell in 3-D, each camera's depth image, and one
//! plot view per group the run has.

use re_sdk::blueprint::{
    Blueprint, ContainerLike, Horizontal, Spatial2DView, Spatial3DView, TimeSeriesView, Vertical,
};
use workcell_scene::Scene;

use crate::observer::Layout;

/// The viewer layout: the cell in 3-D, the depth images, and the plots by group.
pub(super) fn blueprint(scene: &Scene, layout: &Layout) -> Blueprint {
    let mut side: Vec<ContainerLike> = scene
        .cameras
        .iter()
        .map(|c| {
            Spatial2DView::new(format!("depth: {}", c.name))
                .with_origin(format!("world/cameras/{}", c.name))
                .into()
        })
        .collect();
    if !scene.cameras.is_empty() {
        side.push(
            Spatial3DView::new("what no camera sees")
                .with_origin("world")
                .with_contents([
                    "+ /world/robot/**",
                    "+ /world/floor/**",
                    "+ /world/cameras/**",
                    "+ /world/coverage/**",
                    "+ /world/cell/unseen/**",
                ])
                .into(),
        );
    }
    side.push(
        TimeSeriesView::new("distance to obstacles and people (m)")
            .with_origin("plots/distance")
            .into(),
    );
    side.push(
        TimeSeriesView::new("joint torques (N·m)")
            .with_origin("plots/torque")
            .into(),
    );
    side.push(
        TimeSeriesView::new("end-effector position error (m)")
            .with_contents(["plots/ee_error_m"])
            .into(),
    );
    if layout.signals {
        side.push(
            TimeSeriesView::new("controller: obstacle distance, priority, elbow error")
                .with_origin("plots/controller")
                .into(),
        );
    }
    if layout.forces {
        side.push(
            TimeSeriesView::new("largest repulsive force (N)")
                .with_contents(["plots/repulsive_force_n"])
                .into(),
        );
    }
    if layout.ssm {
        side.push(
            TimeSeriesView::new("SSM: S and S_p per person, speed scale, protective stop")
                .with_origin("plots/ssm")
                .into(),
        );
    }
    if layout.sensor_health {
        side.push(
            TimeSeriesView::new("sensor health: readings, mismatch, unknown, stop")
                .with_origin("plots/sensor")
                .into(),
        );
    }
    Blueprint::new(
        Horizontal::new([
            // The robot and the people first: the cameras' unseen region and the cell's
            // unseen hazard, thousands of dots, are in a view of their own.
            Spatial3DView::new("cell")
                .with_origin("world")
                .with_contents([
                    "+ /world/**",
                    "- /world/coverage/**",
                    "- /world/cell/unseen/**",
                ])
                .into(),
            Vertical::new(side).into(),
        ])
        .with_column_shares([0.6, 0.4]),
    )
    .with_auto_views(false)
}
