//! Lift's per-reset cube size: editing the compiled model must equal recompiling the XML.

use std::sync::Arc;

use envs::sim::{Data, Model};
use envs::tasks::lift::resize_cube;

#[test]
fn resized_cube_equals_a_recompiled_scene() {
    let path = envs::assets_dir().join("scenes/lift.xml");
    let xml = std::fs::read_to_string(&path).unwrap();
    let base = Model::from_xml_file(&path).unwrap();
    let h = [0.0205, 0.0219, 0.0201];
    let old = "size=\"0.021097627007854648 0.021430378732744837 0.021205526752143287\"";
    assert!(xml.contains(old), "scene changed: update this test");
    let recompiled_xml = xml.replace(old, &format!("size=\"{} {} {}\"", h[0], h[1], h[2]));
    let compiled = Arc::new(
        Model::from_xml_str(&recompiled_xml, path.parent().unwrap(), "recompiled").unwrap(),
    );
    let edited = Arc::new(resize_cube(&base, h).unwrap());
    let (g, b) = (edited.geom_id("cube_g0").unwrap(), edited.body_id("cube_main").unwrap());
    let rel = |a: f64, c: f64| (a - c).abs() / c.abs().max(1e-300);
    assert_eq!(edited.geom_size(g), compiled.geom_size(g));
    assert!(rel(edited.body_mass(b), compiled.body_mass(b)) < 1e-12);
    for k in 0..3 {
        assert!(rel(edited.body_inertia(b)[k], compiled.body_inertia(b)[k]) < 1e-9, "{k}");
    }
    assert!(rel(edited.geom_rbound(g), compiled.geom_rbound(g)) < 1e-12);
    for i in 0..edited.nbody() {
        assert!(
            rel(edited.body_subtreemass(i), compiled.body_subtreemass(i)) < 1e-12,
            "subtreemass {i}"
        );
        for k in 0..2 {
            let (x, y) = (edited.body_invweight0(i)[k], compiled.body_invweight0(i)[k]);
            assert!((x - y).abs() <= 1e-9 * y.abs().max(1.0), "invweight0 body {i}: {x} vs {y}");
        }
    }
    for (x, y) in edited.dof_invweight0().iter().zip(compiled.dof_invweight0()) {
        assert!((x - y).abs() <= 1e-9 * y.abs().max(1.0), "dof_invweight0 {x} vs {y}");
    }
    assert!(rel(edited.stat_meaninertia(), compiled.stat_meaninertia()) < 1e-9);
    // The base model is untouched.
    assert_ne!(base.geom_size(g), h);
    // And the dynamics agree: drop the cube onto the table from the same state.
    let run = |m: Arc<Model>| {
        let mut d = Data::new(m.clone()).unwrap();
        let adr = m.jnt_qposadr(m.joint_id("cube_joint0").unwrap());
        d.qpos_mut()[adr..adr + 3].copy_from_slice(&[0.01, -0.02, 0.9]);
        for _ in 0..300 {
            d.step().unwrap();
        }
        d.state()
    };
    let (a, c) = (run(edited), run(compiled));
    let err = a.iter().zip(&c).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
    assert!(err < 1e-9, "rollout differs by {err:.3e}");
}
