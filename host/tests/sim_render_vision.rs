//! The simulator's frames through the host's vision: rendered cup and ball centroids agree with
//! the true projections of the world's ground truth within 0.5 px, across poses and lightings.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use host::capture::{Camera, Side};
use host::sim_rig::{LightingPreset, SimRig, WorldConfig};
use host::vision::{find_ball, CupFinder, CupFinderConfig};

#[test]
fn rendered_centroids_match_projected_truth() {
    let finder = CupFinder::new(CupFinderConfig::default());
    let mut worst_cup: f64 = 0.0;
    let mut worst_ball: f64 = 0.0;
    let poses = [
        (3_200.0, 0.05, 0.0, [60.0, 1_400.0]),
        (4_300.0, -0.12, 0.3, [-120.0, 1_700.0]),
        (5_500.0, 0.0, -0.2, [200.0, 2_300.0]),
    ];
    for (k, (dist, bearing, heading, ball)) in poses.into_iter().enumerate() {
        for preset in LightingPreset::ALL {
            let rig = SimRig::new(WorldConfig {
                seed: 100 + k as u64,
                ..WorldConfig::default()
            })
            .unwrap();
            rig.set_lighting(preset.lighting());
            rig.set_robot_pose([0.0, 0.0], heading);
            rig.set_cup_from_robot(dist, bearing).unwrap();
            let b = rig.robot_to_world([ball[0], ball[1], 0.0]);
            rig.place_ball_world(b[0], b[1]).unwrap();
            let cup = rig.cup_robot_mm().unwrap();
            let ball = rig.ball_robot_mm().unwrap();
            for side in [Side::Left, Side::Right] {
                let frame = rig.camera(side).next_frame().unwrap().frame;
                let (ci, cj) = rig.project_robot(side, cup).unwrap();
                let det = finder
                    .find(&frame)
                    .unwrap_or_else(|| panic!("no cup: pose {k} {preset:?} {side}"));
                let e = (det.centroid_i - ci).hypot(det.centroid_j - cj);
                worst_cup = worst_cup.max(e);
                assert!(
                    e < 0.5,
                    "cup pose {k} {preset:?} {side}: {det:?} vs ({ci:.2}, {cj:.2})"
                );
                let (bi, bj) = rig.project_robot(side, ball).unwrap();
                let bd = find_ball(&frame, 4).expect("ball found");
                let e = (bd.centroid_i - bi).hypot(bd.centroid_j - bj);
                worst_ball = worst_ball.max(e);
                assert!(
                    e < 0.5,
                    "ball pose {k} {preset:?} {side}: {bd:?} vs ({bi:.2}, {bj:.2})"
                );
            }
        }
    }
    eprintln!("worst cup error {worst_cup:.3} px, worst ball error {worst_ball:.3} px");
}
