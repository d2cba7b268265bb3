//! `run.mcap`: the trials of an evaluation one after another on one time line, as
//! Foxglove opens it (mcap-scene): the table, the surface, the target region and both
//! robots' collision primitives on `/scene`, every link of both arms and each obstacle
//! on `/tf`, the obstacles on `/obstacles`, the contact force on `/force` (plot
//! `/force.normal` against `/force.reference`) and the powder map on `/powder`.

use crate::bed::Testbed;
use crate::exec::ExecResult;
use anyhow::{Context, Result};
use mcap_scene::{Entity, GridMsg, Primitive, Recorder, Transform, robot_entities};
use nalgebra::{Translation3, UnitQuaternion, Vector2, Vector3};
use std::path::Path;
use tamp_core::{Kinematics, Pose, Shape};
use tamp_planner::ArmId;

/// Pause between two trials on the recording's time line (s).
const GAP: f64 = 1.0;

fn boxed(id: &str, pose: Pose, half: Vector3<f64>, color: [f64; 4]) -> Entity {
    Entity {
        id: id.to_string(),
        frame_id: "world".to_string(),
        primitives: vec![Primitive {
            pose,
            shape: Shape::Box { half_extents: half },
            color,
        }],
    }
}

/// Writes the trials that ran (`None`: a trial that did not execute) to `path`;
/// `table_dz` is the surface's true offset. Returns the number of messages.
pub fn write(
    path: &Path,
    bed: &Testbed,
    trials: &[Option<ExecResult>],
    table_dz: f64,
) -> Result<u64> {
    let mut rec = Recorder::create(path).with_context(|| format!("creating {}", path.display()))?;
    let scene = &bed.scene;
    let mut surface = scene.surface.pose();
    surface.translation.z += table_dz;
    let (ax, _) = scene.region_axes();
    let region_yaw = ax.y.atan2(ax.x);
    let z_top = scene.surface_height() + table_dz;
    let mut statics = vec![
        boxed(
            "table",
            scene.table.pose(),
            scene.table.half_extents(),
            [0.55, 0.42, 0.3, 1.0],
        ),
        boxed(
            "surface",
            surface,
            scene.surface.half_extents(),
            [0.95, 0.95, 0.95, 1.0],
        ),
        boxed(
            "region",
            Pose::from_parts(
                Translation3::new(scene.region.center[0], scene.region.center[1], z_top + 2e-4),
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), region_yaw),
            ),
            Vector3::new(scene.region.size[0] / 2.0, scene.region.size[1] / 2.0, 1e-4),
            [0.3, 0.5, 1.0, 0.35],
        ),
    ];
    let colors = [[1.0, 0.55, 0.1, 0.9], [0.85, 0.85, 0.9, 0.9]];
    for id in ArmId::BOTH {
        let a = bed.arm(id);
        statics.extend(robot_entities(
            a.collider.geometry(),
            &format!("{}/", a.name),
            colors[id.index()],
        ));
    }
    rec.scene("/scene", 0.0, &statics)?;
    let mut t0 = 0.0;
    let mut poses: [Vec<Pose>; 2] =
        ArmId::BOTH.map(|id| vec![Pose::identity(); bed.arm(id).model.num_links()]);
    let frames: [Vec<String>; 2] = ArmId::BOTH.map(|id| {
        let a = bed.arm(id);
        a.model
            .link_names()
            .iter()
            .map(|l| format!("{}/{l}", a.name))
            .collect()
    });
    for (k, r) in trials.iter().enumerate() {
        let Some(r) = r else { continue };
        let names: Vec<String> = r
            .obstacle_boxes
            .iter()
            .map(|(n, _)| format!("obstacle/{n}"))
            .collect();
        let obstacles: Vec<Entity> = r
            .obstacle_boxes
            .iter()
            .zip(&names)
            .map(|((_, size), frame)| Entity {
                id: frame.clone(),
                frame_id: frame.clone(),
                primitives: vec![Primitive {
                    pose: Pose::identity(),
                    shape: Shape::Box {
                        half_extents: size / 2.0,
                    },
                    color: [0.2, 0.7, 0.3, 1.0],
                }],
            })
            .collect();
        rec.scene("/obstacles", t0, &obstacles)?;
        let map = &r.powder_before;
        let (nx, ny) = map.shape();
        let c = map.cell_size();
        let corner = map.cell_centre(0, 0) - rotate(region_yaw, Vector2::new(c / 2.0, c / 2.0));
        let grid_pose = Pose::from_parts(
            Translation3::new(corner.x, corner.y, z_top + 5e-4),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), region_yaw),
        );
        for s in &r.snapshots {
            let t = t0 + s.t;
            let mut tfs: Vec<Transform<'_>> = Vec::new();
            for id in ArmId::BOTH {
                let a = bed.arm(id);
                let p = &mut poses[id.index()];
                a.model.link_poses(&s.q[id.index()], p)?;
                for x in p.iter_mut() {
                    *x = a.base * *x;
                }
            }
            for id in ArmId::BOTH {
                for (pose, frame) in poses[id.index()].iter().zip(&frames[id.index()]) {
                    tfs.push(Transform {
                        parent: "world",
                        child: frame,
                        pose: *pose,
                    });
                }
            }
            for (pose, frame) in s.obstacles.iter().zip(&names) {
                tfs.push(Transform {
                    parent: "world",
                    child: frame,
                    pose: *pose,
                });
            }
            rec.transforms(t, &tfs)?;
            rec.scalars(
                "/force",
                t,
                &[
                    ("normal", s.force),
                    ("reference", s.force_ref),
                    ("trial", k as f64),
                ],
            )?;
            if let Some(values) = &s.powder {
                rec.grid(
                    "/powder",
                    t,
                    &GridMsg {
                        frame_id: "world",
                        pose: grid_pose,
                        columns: nx,
                        rows: ny,
                        cell_size: [c, c],
                        values,
                    },
                )?;
            }
        }
        t0 += r.sim_s + GAP;
    }
    let n = rec.message_count();
    rec.finish()?;
    Ok(n)
}

fn rotate(yaw: f64, v: Vector2<f64>) -> Vector2<f64> {
    let (s, c) = yaw.sin_cos();
    Vector2::new(c * v.x - s * v.y, s * v.x + c * v.y)
}
