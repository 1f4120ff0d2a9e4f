//! The safe MuJoCo layer against the real Debian MuJoCo: loading (file, string, mesh), stepping,
//! state round trips, names, robot maths, warnings, threads, and every user-reachable error.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use envs::sim::{Data, Model, ObjKind, SimError, Warning};

fn data_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data")
}

fn scene() -> Arc<Model> {
    Arc::new(Model::from_xml_file(data_dir().join("mesh_scene.xml")).expect("test scene loads"))
}

fn scene_xml() -> String {
    std::fs::read_to_string(data_dir().join("mesh_scene.xml")).unwrap()
}

#[test]
fn version_check_passes_on_the_installed_library() {
    assert_eq!(envs::sim::mujoco_version().unwrap(), mujoco_sys::header_version());
}

#[test]
fn loads_a_model_with_a_mesh_file() {
    let m = scene();
    assert_eq!((m.nq(), m.nv(), m.nu(), m.nmesh()), (8, 7, 1, 1));
    assert_eq!(m.nbody(), 3);
    assert_eq!(m.state_len(), 16);
    assert!((m.timestep() - 0.002).abs() < 1e-15);
    // density 1000 kg/m³ × (0.1 m)³ = 1 kg: proves the STL was read, not a placeholder.
    let box_body = m.body_id("box").unwrap();
    // STL vertices are f32, so the mesh volume carries ~1e-7 relative error.
    assert!((m.body_mass(box_body) - 1.0).abs() < 1e-6, "mass {}", m.body_mass(box_body));
    assert_eq!(m.geom_size(m.geom_id("arm_geom").unwrap())[0], 0.02);
    assert_eq!(m.actuator_ctrlrange(0), [-1.0, 1.0]);
}

#[test]
fn loads_from_a_string_with_paths_resolved_against_a_directory() {
    let m = Model::from_xml_str(&scene_xml(), data_dir(), "inline scene").unwrap();
    assert_eq!(m.nmesh(), 1);
    assert_eq!(m.origin(), "inline scene");
    let file = scene();
    assert_eq!(m.body_mass(1), file.body_mass(1));
}

#[test]
fn steps_under_gravity() {
    let m = scene();
    let mut d = Data::new(m.clone()).unwrap();
    let z0 = d.qpos()[2];
    for _ in 0..100 {
        d.step().unwrap();
    }
    assert!((d.time() - 0.2).abs() < 1e-12);
    // Free fall for 0.2 s: z drops by g t²/2 ≈ 0.196 m (the cube starts 0.45 m above the floor).
    let dz = z0 - d.qpos()[2];
    assert!((dz - 0.5 * 9.81 * 0.2f64.powi(2)).abs() < 0.01, "dz {dz}");
    d.step1().unwrap();
    d.step2().unwrap();
    assert!((d.time() - 0.202).abs() < 1e-12);
}

#[test]
fn state_round_trip_is_identical() {
    let m = scene();
    let mut d = Data::new(m.clone()).unwrap();
    d.ctrl_mut()[0] = 0.7;
    for _ in 0..50 {
        d.step().unwrap();
    }
    let s = d.state();
    assert_eq!(s.len(), m.state_len());
    let mut e = Data::new(m.clone()).unwrap();
    e.set_state(&s).unwrap();
    assert_eq!(e.state(), s);
    // And the same future from the same state and control.
    e.ctrl_mut()[0] = 0.7;
    d.step().unwrap();
    e.step().unwrap();
    assert_eq!(e.state(), d.state());
}

#[test]
fn wrong_state_length_is_an_error_and_changes_nothing() {
    let m = scene();
    let mut d = Data::new(m).unwrap();
    let before = d.state();
    let err = d.set_state(&[0.0; 15]).unwrap_err();
    assert!(matches!(err, SimError::StateLength { expected: 16, got: 15, .. }));
    let msg = err.to_string();
    assert!(msg.contains("length 15") && msg.contains("expected 1 + nq + nv = 16"), "{msg}");
    assert!(msg.contains("mesh_scene.xml"), "{msg}");
    assert_eq!(d.state(), before);
}

#[test]
fn name_lookups() {
    let m = scene();
    assert_eq!(m.body_id("world").unwrap(), 0);
    assert_eq!(m.body_id("arm").unwrap(), 2);
    assert_eq!(m.joint_id("hinge").unwrap(), 1);
    assert_eq!(m.jnt_qposadr(1), 7);
    assert_eq!(m.jnt_dofadr(1), 6);
    assert_eq!(m.geom_id("box_geom").unwrap(), 1);
    assert_eq!(m.site_id("tip").unwrap(), 1);
    assert_eq!(m.actuator_id("motor").unwrap(), 0);
    assert_eq!(m.id(ObjKind::Mesh, "cube").unwrap(), 0);
    assert_eq!(m.name(ObjKind::Geom, 2), Some("arm_geom"));
    assert_eq!(m.name(ObjKind::Geom, 99), None);
}

#[test]
fn unknown_name_is_an_error_that_names_it() {
    let m = scene();
    for (kind, r) in [
        ("body", m.body_id("nope")),
        ("joint", m.joint_id("nope")),
        ("geom", m.geom_id("nope")),
        ("site", m.site_id("nope")),
        ("actuator", m.actuator_id("nope")),
    ] {
        let msg = r.unwrap_err().to_string();
        assert!(msg.contains(&format!("no {kind} named \"nope\"")), "{msg}");
        assert!(msg.contains("mesh_scene.xml"), "{msg}");
    }
    assert!(m.body_id("nul\0byte").is_err());
}

#[test]
fn malformed_xml_is_an_error_with_mujocos_message_and_the_file() {
    let dir = tempdir("malformed");
    let path = dir.join("broken.xml");
    std::fs::write(&path, "<mujoco><worldbody><geom type=\"sphere\" size=\"0.1\"></worldbody>")
        .unwrap();
    let msg = Model::from_xml_file(&path).unwrap_err().to_string();
    assert!(msg.contains("broken.xml"), "{msg}");
    assert!(msg.contains("XML"), "{msg}");
    // Schema errors too, not only syntax.
    std::fs::write(&path, "<mujoco><worldbody><geom bogus=\"1\"/></worldbody></mujoco>").unwrap();
    let msg = Model::from_xml_file(&path).unwrap_err().to_string();
    assert!(msg.contains("bogus"), "{msg}");
    let msg = Model::from_xml_str("<mujoco><worldbody>", &dir, "snippet").unwrap_err().to_string();
    assert!(msg.contains("snippet"), "{msg}");
}

#[test]
fn missing_mesh_is_an_error_naming_the_mesh_file() {
    let xml = scene_xml().replace("cube.stl", "no_such_cube.stl");
    let msg = Model::from_xml_str(&xml, data_dir(), "edited scene").unwrap_err().to_string();
    assert!(msg.contains("no_such_cube.stl"), "{msg}");
    assert!(msg.contains("edited scene"), "{msg}");
}

#[test]
fn missing_model_file_is_an_io_error() {
    let msg = Model::from_xml_file("/nonexistent/model.xml").unwrap_err().to_string();
    assert!(msg.contains("/nonexistent/model.xml"), "{msg}");
}

#[test]
fn mujoco_fatal_error_becomes_an_err_not_exit() {
    // A stack too small for contact solving makes mj_stackAlloc call mju_error, whose default is
    // exit(). With nstack=200 the model compiles and falls freely; the first contact overflows.
    let xml = scene_xml().replace("<option ", "<size nstack=\"200\"/><option ");
    let m = Arc::new(Model::from_xml_str(&xml, data_dir(), "tiny stack").unwrap());
    let mut d = Data::new(m).unwrap();
    let err = (0..400).find_map(|_| d.step().err()).expect("the first contact overflows the stack");
    let msg = err.to_string();
    assert!(matches!(err, SimError::Fatal { call: "mj_step", .. }), "{msg}");
    assert!(msg.contains("Stack overflow"), "{msg}");
    // The data was reset, and the process is alive and can keep simulating.
    assert_eq!(d.time(), 0.0);
    d.step().unwrap();
    // Too small even for the compiler's own forward pass: an Err from the load.
    let xml = scene_xml().replace("<option ", "<size nstack=\"100\"/><option ");
    let msg = Model::from_xml_str(&xml, data_dir(), "tinier stack").unwrap_err().to_string();
    assert!(msg.contains("tinier stack") && msg.contains("Stack overflow"), "{msg}");
}

#[test]
fn jacobian_mass_matrix_and_bias() {
    let m = scene();
    let mut d = Data::new(m.clone()).unwrap();
    d.forward().unwrap();
    let nv = m.nv();
    let mut mm = vec![0.0; nv * nv];
    d.full_mass_matrix(&mut mm).unwrap();
    let mass = m.body_mass(m.body_id("box").unwrap());
    // Free body: the translational block of M is its mass times I₃.
    for i in 0..3 {
        for j in 0..3 {
            assert!((mm[i * nv + j] - if i == j { mass } else { 0.0 }).abs() < 1e-12);
        }
    }
    // Gravity bias on the free body's z dof is m g.
    assert!((d.qfrc_bias()[2] - mass * 9.81).abs() < 1e-12, "{}", d.qfrc_bias()[2]);
    // The tip of the 0.2 m arm (hinge about y) moves in -z at 0.2 m/rad.
    let tip = m.site_id("tip").unwrap();
    let (mut jp, mut jr) = (vec![0.0; 3 * nv], vec![0.0; 3 * nv]);
    d.jac_site(tip, &mut jp, &mut jr).unwrap();
    let hinge_dof = m.jnt_dofadr(m.joint_id("hinge").unwrap());
    assert!((jp[2 * nv + hinge_dof] + 0.2).abs() < 1e-9, "{jp:?}");
    assert!((jr[nv + hinge_dof] - 1.0).abs() < 1e-12);
    assert!((d.site_xpos(tip)[0] - 0.7).abs() < 1e-12);
    assert_eq!(d.site_xmat(tip), [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]);
    assert_eq!(d.body_xquat(m.body_id("box").unwrap()), [1.0, 0.0, 0.0, 0.0]);
    assert_eq!(d.body_xpos(m.body_id("box").unwrap()), [0.0, 0.0, 0.5]);
    assert!(d.jac_site(tip, &mut jp[1..], &mut jr).is_err());
    assert!(d.full_mass_matrix(&mut mm[1..]).is_err());
}

#[test]
fn contacts_are_reported() {
    let m = scene();
    let mut d = Data::new(m.clone()).unwrap();
    for _ in 0..400 {
        d.step().unwrap();
    }
    let floor = m.geom_id("floor").unwrap();
    let boxg = m.geom_id("box_geom").unwrap();
    assert!(d.ncon() > 0);
    assert!(d
        .contacts()
        .any(|c| (c.geom1, c.geom2) == (floor, boxg) || (c.geom1, c.geom2) == (boxg, floor)));
}

#[test]
fn bad_qacc_warning_is_counted_not_fatal() {
    let m = scene();
    let mut d = Data::new(m).unwrap();
    assert!(!d.is_unstable());
    d.qfrc_applied_mut()[2] = 1e30;
    d.step().unwrap();
    assert!(
        d.warning_count(Warning::BadQacc) > 0,
        "{:?}",
        Warning::ALL.map(|w| d.warning_count(w))
    );
    assert!(d.is_unstable());
    let warnings = envs::sim::take_warnings();
    assert!(warnings.iter().any(|w| w.contains("QACC") && w.contains("unstable")), "{warnings:?}");
    d.reset();
    assert!(!d.is_unstable());
}

#[test]
fn many_data_share_one_model_across_threads() {
    let m = scene();
    let run = |m: Arc<Model>| {
        let mut d = Data::new(m).unwrap();
        d.ctrl_mut()[0] = -0.3;
        for _ in 0..200 {
            d.step().unwrap();
        }
        d.state()
    };
    let handles: Vec<_> = (0..3)
        .map(|_| {
            let m = m.clone();
            std::thread::spawn(move || run(m))
        })
        .collect();
    let results: Vec<_> = handles.into_iter().map(|h| h.join().unwrap()).collect();
    assert!(results.iter().all(|r| *r == results[0]));
}

// Compile-time checks: Model is Send + Sync, Data is Send.
const _: () = {
    const fn send_sync<T: Send + Sync>() {}
    const fn send<T: Send>() {}
    send_sync::<Model>();
    send::<Data>();
};

fn tempdir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("dgn-sim-test-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}
