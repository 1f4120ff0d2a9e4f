//! Headless rendering: what a frame shows, checked against the simulation's own geometry by
//! projecting world points through the camera (independently of MuJoCo's renderer).

use envs::sim::{Camera, Caption, Image, Look, ObjKind, Renderer, SimError};
use envs::{EnvConfig, RobosuiteEnv, TaskKind};

const W: usize = 320;
const H: usize = 240;

fn lift() -> RobosuiteEnv {
    let mut env = RobosuiteEnv::new(EnvConfig::new(TaskKind::Lift)).unwrap();
    env.reset(3).unwrap();
    env
}

/// The pixel (column, row from the top) where world point `p` appears in camera `cam`.
fn project(env: &RobosuiteEnv, cam: usize, p: [f64; 3]) -> (usize, usize) {
    let (c, r) = (env.data().cam_xpos(cam), env.data().cam_xmat(cam));
    let d = [p[0] - c[0], p[1] - c[1], p[2] - c[2]];
    // Camera axes are the columns of the row-major xmat; it looks along −z.
    let v: Vec<f64> = (0..3).map(|k| r[k] * d[0] + r[3 + k] * d[1] + r[6 + k] * d[2]).collect();
    assert!(v[2] < 0.0, "point behind the camera");
    let f = (H as f64 / 2.0) / (env.model().cam_fovy(cam).to_radians() / 2.0).tan();
    let x = W as f64 / 2.0 + f * v[0] / -v[2];
    let y = H as f64 / 2.0 - f * v[1] / -v[2];
    assert!(x >= 0.0 && y >= 0.0 && x < W as f64 && y < H as f64, "({x}, {y}) off the image");
    (x as usize, y as usize)
}

fn geom_pixel(env: &RobosuiteEnv, img: &Image, cam: usize, geom: &str) -> [u8; 3] {
    let g = env.model().geom_id(geom).unwrap();
    let (x, y) = project(env, cam, env.data().geom_xpos(g));
    img.pixel(x, y)
}

#[test]
fn a_lift_frame_shows_the_robot_the_cube_and_the_table_where_the_simulation_has_them() {
    let mut env = lift();
    let mut r = Renderer::new(W, H, Look::Groups).unwrap();
    let img = r.render(env.data_mut(), &Camera::parse("frontview"), None).unwrap();
    assert_eq!((img.width, img.height, img.rgb.len()), (W, H, W * H * 3));

    // Not blank: many distinct colours, and no single colour covers most of the frame.
    let mut counts = std::collections::HashMap::new();
    for p in img.rgb.chunks_exact(3) {
        *counts.entry([p[0], p[1], p[2]]).or_insert(0usize) += 1;
    }
    assert!(counts.len() > 200, "{} distinct colours", counts.len());
    assert!(*counts.values().max().unwrap() < W * H / 2);

    let cam = env.model().id(ObjKind::Camera, "frontview").unwrap();
    // The cube (rgba 0.5 0 0 in robosuite's model: a dark red, shaded) at its centre.
    let [r_, g, b] = geom_pixel(&env, &img, cam, "cube_g0");
    assert!(r_ > 40 && r_ > 2 * g && r_ > 2 * b, "cube pixel {:?}", [r_, g, b]);
    // The arm's links are drawn white-grey in the Groups look, the hand dark grey.
    let arm: Vec<[u8; 3]> = ["robot0_link3_collision", "robot0_link4_collision"]
        .iter()
        .map(|n| geom_pixel(&env, &img, cam, n))
        .collect();
    for p in &arm {
        assert!(p.iter().all(|&c| c > 120), "arm pixel {p:?}");
        assert!(p.iter().max().unwrap() - p.iter().min().unwrap() < 30, "arm pixel {p:?} not grey");
    }
    let hand = geom_pixel(&env, &img, cam, "gripper0_hand_collision");
    assert!(hand.iter().all(|&c| c < 90), "hand pixel {hand:?}");
    // The table top, in front of the cube, is wooden: red > green > blue.
    let t = env.model().geom_id("table_collision").unwrap();
    let top = env.data().geom_xpos(t);
    let size = env.model().geom_size(t);
    let (x, y) = project(&env, cam, [top[0] + 0.8 * size[0], top[1], top[2] + size[2]]);
    let [tr, tg, tb] = img.pixel(x, y);
    assert!(tr > tg && tg > tb, "table pixel {:?}", [tr, tg, tb]);

    // The plain look keeps robosuite's collision colours: a green arm.
    let mut plain = Renderer::new(W, H, Look::Plain).unwrap();
    let img = plain.render(env.data_mut(), &Camera::parse("frontview"), None).unwrap();
    let [pr, pg, pb] = geom_pixel(&env, &img, cam, "robot0_link4_collision");
    assert!(pg > 2 * pr && pg > 2 * pb, "plain arm pixel {:?}", [pr, pg, pb]);
}

#[test]
fn the_same_state_renders_to_the_same_image() {
    let mut env = lift();
    let cam = Camera::parse("agentview");
    let caption = Caption { labels: "step".into(), values: "7".into() };
    let mut r = Renderer::new(W, H, Look::Groups).unwrap();
    let a = r.render(env.data_mut(), &cam, Some(&caption)).unwrap();
    let b = r.render(env.data_mut(), &cam, Some(&caption)).unwrap();
    assert!(a == b, "two renders of one state differ");
    // A second renderer (its own GL context) agrees.
    let mut r2 = Renderer::new(W, H, Look::Groups).unwrap();
    assert!(a == r2.render(env.data_mut(), &cam, Some(&caption)).unwrap());
    // The caption is drawn: without it, the top-left corner changes.
    let bare = r.render(env.data_mut(), &cam, None).unwrap();
    assert!(a != bare);
    // A new state is a new picture.
    env.step(&[0.0, 0.0, 1.0, 0.0, 0.0, 0.0, -1.0]).unwrap();
    assert!(a != r.render(env.data_mut(), &cam, Some(&caption)).unwrap());
}

#[test]
fn every_task_renders_from_each_robosuite_camera_and_a_free_one() {
    let mut r = Renderer::new(64, 48, Look::Groups).unwrap();
    for task in TaskKind::ALL {
        let mut env = RobosuiteEnv::new(EnvConfig::new(task)).unwrap();
        let names = ["frontview", "agentview", "birdview", "robot0_eye_in_hand", "free"];
        for name in names {
            let img = r.render(env.data_mut(), &Camera::parse(name), None).unwrap();
            let lit = img.rgb.iter().filter(|&&c| c > 20).count();
            assert!(lit > img.rgb.len() / 10, "{task} {name}: {lit} lit channels");
        }
    }
}

#[test]
fn lift_episodes_with_a_resampled_cube_render_on_one_context() {
    // Lift's model is copied with a new cube size at every reset; the renderer keeps its GL
    // assets (same meshes) and draws the new size.
    let mut env = lift();
    let mut r = Renderer::new(W, H, Look::Groups).unwrap();
    let cam = Camera::parse("frontview");
    let first = r.render(env.data_mut(), &cam, None).unwrap();
    env.reset(4).unwrap();
    let second = r.render(env.data_mut(), &cam, None).unwrap();
    assert!(first != second);
    let mut fresh = Renderer::new(W, H, Look::Groups).unwrap();
    assert!(second == fresh.render(env.data_mut(), &cam, None).unwrap());
}

#[test]
fn a_wrong_camera_or_size_is_a_clear_error() {
    let mut env = lift();
    let mut r = Renderer::new(W, H, Look::Groups).unwrap();
    let e = r.render(env.data_mut(), &Camera::parse("front"), None).unwrap_err();
    assert!(matches!(e, SimError::UnknownCamera { .. }));
    let msg = e.to_string();
    assert!(msg.contains("no camera named \"front\""), "{msg}");
    assert!(msg.contains("frontview") && msg.contains("robot0_eye_in_hand"), "{msg}");
    let e = Renderer::new(8, 4000, Look::Groups).unwrap_err().to_string();
    assert!(e.contains("8x4000") && e.contains("16 to 4096"), "{e}");
}

#[test]
fn images_larger_than_the_models_offscreen_buffer_render() {
    // The scenes ask for MuJoCo's default 640x480 offscreen buffer; the renderer enlarges it.
    let mut env = lift();
    let mut r = Renderer::new(800, 600, Look::Groups).unwrap();
    let img = r.render(env.data_mut(), &Camera::parse("frontview"), None).unwrap();
    assert_eq!((img.width, img.height), (800, 600));
    let cam = env.model().id(ObjKind::Camera, "frontview").unwrap();
    let g = env.model().geom_id("cube_g0").unwrap();
    // Project at this size (the helper assumes W x H): scale the 320x240 projection.
    let (x, y) = project(&env, cam, env.data().geom_xpos(g));
    let [r_, gg, b] = img.pixel(x * 800 / W, y * 600 / H);
    assert!(r_ > 2 * gg && r_ > 2 * b, "cube pixel {:?}", [r_, gg, b]);
}

#[test]
fn multisampling_is_a_choice_with_a_bound() {
    let mut env = lift();
    let cam = Camera::parse("frontview");
    let mut smooth = Renderer::new(W, H, Look::Groups).unwrap();
    let mut sharp = Renderer::new(W, H, Look::Groups).unwrap().with_multisamples(0).unwrap();
    let (a, b) = (
        smooth.render(env.data_mut(), &cam, None).unwrap(),
        sharp.render(env.data_mut(), &cam, None).unwrap(),
    );
    // Same picture, different edges: most pixels agree, some do not.
    let differ = a.rgb.chunks_exact(3).zip(b.rgb.chunks_exact(3)).filter(|(p, q)| p != q).count();
    assert!(differ > 0 && differ < W * H / 10, "{differ} pixels differ");
    let e = Renderer::new(W, H, Look::Groups).unwrap().with_multisamples(17).unwrap_err();
    assert!(e.to_string().contains("expected 0 to 16"), "{e}");
}

#[test]
fn a_demo_files_full_model_shows_the_coloured_cube_not_its_untextured_visual_twin() {
    // dgn-rs writes robosuite's full model as each demo's model_file; its `cube_g0_vis` lost its
    // texture here and is white, and it encloses the red collision cube.
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../tests/fixtures/robomimic/dgn_written_lift.hdf5");
    let f = envs::robomimic::DemoFile::open(&path).unwrap();
    let demo = &f.demos().unwrap()[0];
    let states = f.array(&format!("data/{demo}/states")).unwrap();
    let xml = f.attr_string(&format!("data/{demo}"), "model_file").unwrap();
    let mut env = RobosuiteEnv::new(EnvConfig::new(TaskKind::Lift)).unwrap();
    env.reset_to(states.row(0), Some((&xml, "model_file"))).unwrap();
    assert!(env.model().geom_id("cube_g0_vis").is_ok());
    let cam_id = env.model().id(ObjKind::Camera, "frontview").unwrap();
    let cam = Camera::parse("frontview");
    let groups = Renderer::new(W, H, Look::Groups).unwrap().render(env.data_mut(), &cam, None);
    let plain = Renderer::new(W, H, Look::Plain).unwrap().render(env.data_mut(), &cam, None);
    let [r, g, b] = geom_pixel(&env, &groups.unwrap(), cam_id, "cube_g0");
    assert!(r > 40 && r > 2 * g && r > 2 * b, "groups cube pixel {:?}", [r, g, b]);
    let [r, g, b] = geom_pixel(&env, &plain.unwrap(), cam_id, "cube_g0");
    assert!(g > 80 && b > 80, "plain cube pixel {:?}: the visual twin should cover it", [r, g, b]);
}
