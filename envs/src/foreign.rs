//! Loading a `model_file` from a robosuite or robomimic HDF5 file: XML that `mj_saveLastXML` wrote
//! on someone else's machine, with absolute paths into their robosuite install, compiled by
//! MuJoCo 2.3.x. We remap its asset paths onto our `assets/` tree, drop the attributes 2.2.2 does
//! not know (only where they hold their defaults) and drop visual-only geoms whose meshes we do
//! not ship, which is physics-neutral (robosuite-1.4.1-semantics.md §2).

use std::collections::HashSet;
use std::path::{Component, Path, PathBuf};

use crate::sim::xml::{self, Action};
use crate::sim::{Model, SimError, SimResult};

/// Attributes MuJoCo 2.3 writes that 2.2.2 rejects, with the only value we may drop silently.
const NEWER_ATTRS: [(&str, &str, f64); 2] = [("body", "gravcomp", 0.0), ("general", "actdim", 0.0)];

/// Where a robosuite asset path lands in our tree: the part after `models/assets/`, normalised.
pub fn robosuite_relative(path: &str) -> Option<PathBuf> {
    let i = path.rfind("models/assets/")?;
    let mut out = PathBuf::new();
    for c in Path::new(&path[i + "models/assets/".len()..]).components() {
        match c {
            Component::Normal(s) => out.push(s),
            Component::ParentDir => {
                out.pop();
            }
            _ => {}
        }
    }
    Some(out)
}

/// Adapts a foreign robosuite `model_file` to our assets and MuJoCo 2.2.2, then loads it.
pub fn load_model_file(xml_text: &str, assets_dir: &Path, origin: &str) -> SimResult<Model> {
    let adapted = adapt(xml_text, assets_dir, origin)
        .map_err(|message| SimError::Xml { origin: origin.to_string(), message })?;
    Model::from_xml_str(&adapted, assets_dir, origin)
}

/// The XML rewrite behind [`load_model_file`], exposed for inspection and tests.
pub fn adapt(xml_text: &str, assets_dir: &Path, origin: &str) -> Result<String, String> {
    let resolve = |file: &str| -> Option<PathBuf> {
        let p = match robosuite_relative(file) {
            Some(rel) => assets_dir.join(rel),
            None => PathBuf::from(file),
        };
        p.is_file().then_some(p)
    };
    // Pass 1: which meshes and textures can we not provide?
    let mut missing_meshes = HashSet::new();
    let mut missing_textures = HashSet::new();
    xml::rewrite(xml_text, origin, |el| {
        if let (Some(file), Some(name)) = (el.get("file"), el.get("name")) {
            if resolve(file).is_none() {
                match el.name.as_str() {
                    "mesh" => missing_meshes.insert(name.to_string()),
                    "texture" => missing_textures.insert(name.to_string()),
                    _ => false,
                };
            }
        }
        Ok(Action::Keep)
    })?;
    // Pass 2: rewrite.
    xml::rewrite(xml_text, origin, |el| {
        for (tag, attr, default) in NEWER_ATTRS {
            if el.name == tag {
                if let Some(v) = el.remove(attr) {
                    if v.trim().parse::<f64>().ok() != Some(default) {
                        return Err(format!(
                            "{origin}: <{tag} {attr}=\"{v}\"> needs MuJoCo ≥ 2.3 (2.2.2 only supports the default {default})"
                        ));
                    }
                }
            }
        }
        match el.name.as_str() {
            "compiler" => {
                el.remove("meshdir");
                el.remove("texturedir");
            }
            "mesh" | "texture" | "hfield" | "skin" => {
                let name = el.get("name").unwrap_or("").to_string();
                if el.name == "mesh" && missing_meshes.contains(&name) {
                    return Ok(Action::Drop);
                }
                if el.name == "texture" && missing_textures.contains(&name) {
                    return Ok(Action::Drop);
                }
                if let Some(file) = el.get("file") {
                    match resolve(file) {
                        Some(p) => el.set("file", p.to_string_lossy().into_owned()),
                        None => {
                            return Err(format!(
                                "{origin}: <{} name=\"{name}\"> file {file} is not in {}",
                                el.name,
                                assets_dir.display()
                            ))
                        }
                    }
                }
            }
            "material" if el.get("texture").is_some_and(|t| missing_textures.contains(t)) => {
                el.remove("texture");
            }
            "geom" => {
                if let Some(mesh) = el.get("mesh") {
                    if missing_meshes.contains(mesh) {
                        let visual =
                            el.get("contype") == Some("0") && el.get("conaffinity") == Some("0");
                        if !visual {
                            return Err(format!(
                                "{origin}: colliding geom {:?} uses mesh {mesh:?}, whose file is not in {}",
                                el.get("name").unwrap_or("(unnamed)"),
                                assets_dir.display()
                            ));
                        }
                        return Ok(Action::Drop);
                    }
                }
            }
            _ => {}
        }
        Ok(Action::Keep)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn robosuite_paths_are_normalised() {
        assert_eq!(
            robosuite_relative("/Users/x/robosuite/models/assets/arenas/../textures/wood.png"),
            Some(PathBuf::from("textures/wood.png"))
        );
        assert_eq!(robosuite_relative("/tmp/mesh.stl"), None);
    }

    #[test]
    fn non_default_gravcomp_is_refused() {
        let xml = r#"<mujoco><worldbody><body gravcomp="1"/></worldbody></mujoco>"#;
        let err = adapt(xml, Path::new("/nonexistent"), "f.hdf5:model_file").unwrap_err();
        assert!(err.contains("gravcomp=\"1\"") && err.contains("f.hdf5"), "{err}");
        let xml = r#"<mujoco><worldbody><body gravcomp="0"/></worldbody><actuator><general actdim="0"/></actuator></mujoco>"#;
        let ok = adapt(xml, Path::new("/nonexistent"), "f").unwrap();
        assert!(!ok.contains("gravcomp") && !ok.contains("actdim"), "{ok}");
    }

    #[test]
    fn missing_collision_mesh_is_an_error_visual_one_is_dropped() {
        let xml = r#"<mujoco><asset><mesh name="v" file="/x/robosuite/models/assets/vis.obj"/></asset><worldbody><geom name="g" type="mesh" mesh="v" contype="0" conaffinity="0" group="1"/></worldbody></mujoco>"#;
        let ok = adapt(xml, Path::new("/nonexistent"), "f").unwrap();
        assert!(!ok.contains("vis.obj") && !ok.contains("<geom"), "{ok}");
        let bad = xml.replace(r#" contype="0" conaffinity="0""#, "");
        let err = adapt(&bad, Path::new("/nonexistent"), "f").unwrap_err();
        assert!(err.contains("colliding geom \"g\""), "{err}");
    }
}
