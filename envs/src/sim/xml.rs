//! A small MJCF rewriter: visit every element, edit its attributes or drop it, and write the rest
//! back untouched. MuJoCo 2.2.2 can only load XML from a file, so this is how a model string gets
//! its relative asset paths resolved against a directory, and how foreign `model_file`s are
//! adapted (path remapping, attributes 2.2.2 rejects) before MuJoCo sees them.

use std::path::{Path, PathBuf};

use quick_xml::events::{BytesStart, Event};
use quick_xml::{Reader, Writer, XmlVersion};

/// One element as the visitor sees it.
#[derive(Debug, Clone)]
pub struct Element {
    /// Tag name, e.g. `mesh`.
    pub name: String,
    /// Attributes in document order, unescaped.
    pub attrs: Vec<(String, String)>,
    /// Names of the enclosing elements, outermost first (e.g. `["mujoco", "asset"]`).
    pub path: Vec<String>,
}

impl Element {
    pub fn get(&self, key: &str) -> Option<&str> {
        self.attrs.iter().find(|(k, _)| k == key).map(|(_, v)| v.as_str())
    }

    pub fn set(&mut self, key: &str, value: impl Into<String>) {
        let value = value.into();
        match self.attrs.iter_mut().find(|(k, _)| k == key) {
            Some((_, v)) => *v = value,
            None => self.attrs.push((key.to_string(), value)),
        }
    }

    /// Removes an attribute, returning its value.
    pub fn remove(&mut self, key: &str) -> Option<String> {
        let i = self.attrs.iter().position(|(k, _)| k == key)?;
        Some(self.attrs.remove(i).1)
    }
}

/// What the visitor wants done with an element.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Action {
    Keep,
    /// Drop the element and everything inside it.
    Drop,
}

/// Rewrites `xml`, calling `visit` on every element (start or empty tag). `origin` names the
/// document in error messages. The visitor may return an error, which aborts the rewrite.
pub fn rewrite(
    xml: &str,
    origin: &str,
    mut visit: impl FnMut(&mut Element) -> Result<Action, String>,
) -> Result<String, String> {
    let mut reader = Reader::from_str(xml);
    let mut writer = Writer::new(Vec::with_capacity(xml.len()));
    let mut path: Vec<String> = Vec::new();
    // Depth at which an element is being dropped (everything below is skipped).
    let mut dropping: Option<usize> = None;
    loop {
        let pos = reader.buffer_position();
        let event = reader
            .read_event()
            .map_err(|e| format!("{origin}: XML syntax error near byte {pos}: {e}"))?;
        match event {
            Event::Eof => break,
            Event::Start(start) if dropping.is_some() => {
                path.push(start.name().as_ref().to_string());
            }
            Event::Empty(_) if dropping.is_some() => {}
            Event::Start(start) => {
                let mut el = element(&start, &path, origin)?;
                let action = visit(&mut el)?;
                path.push(el.name.clone());
                match action {
                    Action::Keep => write(&mut writer, Event::Start(build(&el)))?,
                    Action::Drop => dropping = Some(path.len()),
                }
            }
            Event::Empty(start) => {
                let mut el = element(&start, &path, origin)?;
                if visit(&mut el)? == Action::Keep {
                    write(&mut writer, Event::Empty(build(&el)))?;
                }
            }
            Event::End(end) => {
                let depth = path.len();
                path.pop();
                match dropping {
                    Some(d) if depth > d => {}
                    Some(d) if depth == d => dropping = None,
                    _ => write(&mut writer, Event::End(end))?,
                }
            }
            other => {
                if dropping.is_none() {
                    write(&mut writer, other)?;
                }
            }
        }
    }
    if !path.is_empty() {
        return Err(format!("{origin}: XML ends inside <{}>", path.join("><")));
    }
    String::from_utf8(writer.into_inner()).map_err(|e| format!("{origin}: {e}"))
}

fn element(start: &BytesStart, path: &[String], origin: &str) -> Result<Element, String> {
    let name = start.name().as_ref().to_string();
    let mut attrs = Vec::new();
    for a in start.attributes() {
        let a = a.map_err(|e| format!("{origin}: bad attribute in <{name}>: {e}"))?;
        let key = a.key.as_ref().to_string();
        let value = a
            .normalized_value(XmlVersion::Implicit1_0)
            .map_err(|e| format!("{origin}: bad value of {name}@{key}: {e}"))?
            .into_owned();
        attrs.push((key, value));
    }
    Ok(Element { name, attrs, path: path.to_vec() })
}

fn build(el: &Element) -> BytesStart<'static> {
    let mut s = BytesStart::new(el.name.clone());
    for (k, v) in &el.attrs {
        s.push_attribute((k.as_str(), v.as_str()));
    }
    s
}

fn write(w: &mut Writer<Vec<u8>>, e: Event) -> Result<(), String> {
    w.write_event(e).map_err(|e| format!("cannot write XML: {e}"))
}

/// The attributes of each element that name asset files, and the `<compiler>` directory that
/// MuJoCo prefixes them with (`None`: relative to the model file itself).
fn file_attrs(tag: &str) -> (&'static [&'static str], Option<&'static str>) {
    match tag {
        "mesh" | "skin" | "hfield" => (&["file"], Some("meshdir")),
        "texture" => (
            &["file", "fileright", "fileleft", "fileup", "filedown", "filefront", "fileback"],
            Some("texturedir"),
        ),
        "include" => (&["file"], None),
        _ => (&[], None),
    }
}

/// Makes every relative asset path in `xml` absolute, as MuJoCo would have resolved it had the
/// XML been a file in `base_dir`, and removes the `<compiler>` directories it folded in.
pub fn absolutize_asset_paths(xml: &str, base_dir: &Path, origin: &str) -> Result<String, String> {
    // MuJoCo applies the last value of meshdir/texturedir/assetdir seen in any <compiler>.
    let mut dirs: Vec<(String, String)> = Vec::new();
    rewrite(xml, origin, |el| {
        if el.name == "compiler" {
            for key in ["meshdir", "texturedir", "assetdir"] {
                if let Some(v) = el.get(key) {
                    dirs.retain(|(k, _)| k != key);
                    dirs.push((key.to_string(), v.to_string()));
                }
            }
        }
        Ok(Action::Keep)
    })?;
    let dir_of = |key: &str| -> PathBuf {
        let d = dirs
            .iter()
            .find(|(k, _)| k == key)
            .or_else(|| dirs.iter().find(|(k, _)| k == "assetdir"))
            .map(|(_, v)| v.as_str())
            .unwrap_or("");
        base_dir.join(d)
    };
    rewrite(xml, origin, |el| {
        if el.name == "compiler" {
            for key in ["meshdir", "texturedir", "assetdir"] {
                el.remove(key);
            }
            return Ok(Action::Keep);
        }
        let (keys, dir_key) = file_attrs(&el.name);
        for key in keys {
            if let Some(v) = el.get(key) {
                if !Path::new(v).is_absolute() {
                    let dir = dir_key.map(dir_of).unwrap_or_else(|| base_dir.to_path_buf());
                    let full = dir.join(v);
                    el.set(key, full.to_string_lossy().into_owned());
                }
            }
        }
        Ok(Action::Keep)
    })
}

/// Every asset file an MJCF names, as `(tag, attribute, path)`, in document order.
pub fn asset_files(xml: &str, origin: &str) -> Result<Vec<(String, String, String)>, String> {
    let mut out = Vec::new();
    rewrite(xml, origin, |el| {
        for key in file_attrs(&el.name).0 {
            if let Some(v) = el.get(key) {
                out.push((el.name.clone(), key.to_string(), v.to_string()));
            }
        }
        Ok(Action::Keep)
    })?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_untouched_documents_equivalent() {
        let xml = r#"<mujoco model="m"><!-- c --><worldbody><geom name="a" size="1 &amp; 2"/></worldbody></mujoco>"#;
        let out = rewrite(xml, "t", |_| Ok(Action::Keep)).unwrap();
        assert_eq!(out, xml);
    }

    #[test]
    fn drops_subtrees_and_edits_attributes() {
        let xml = r#"<mujoco><worldbody><body name="b"><geom name="g"/><body><geom/></body></body><geom name="k" gravcomp="0"/></worldbody></mujoco>"#;
        let out = rewrite(xml, "t", |el| {
            el.remove("gravcomp");
            Ok(if el.get("name") == Some("b") { Action::Drop } else { Action::Keep })
        })
        .unwrap();
        assert_eq!(out, r#"<mujoco><worldbody><geom name="k"/></worldbody></mujoco>"#);
    }

    #[test]
    fn element_path_tracks_nesting() {
        let xml = r#"<mujoco><asset><mesh file="a.stl"/></asset></mujoco>"#;
        let mut seen = Vec::new();
        rewrite(xml, "t", |el| {
            seen.push((el.name.clone(), el.path.join("/")));
            Ok(Action::Keep)
        })
        .unwrap();
        assert_eq!(seen[2], ("mesh".to_string(), "mujoco/asset".to_string()));
    }

    #[test]
    fn absolutizes_against_meshdir() {
        let xml = r#"<mujoco><compiler meshdir="meshes" angle="radian"/><asset><mesh file="a.stl"/><mesh file="/abs/b.stl"/><texture file="t.png"/></asset></mujoco>"#;
        let out = absolutize_asset_paths(xml, Path::new("/base"), "t").unwrap();
        assert!(out.contains(r#"<compiler angle="radian"/>"#), "{out}");
        assert!(out.contains(r#"file="/base/meshes/a.stl""#), "{out}");
        assert!(out.contains(r#"file="/abs/b.stl""#), "{out}");
        assert!(out.contains(r#"file="/base/t.png""#), "{out}");
    }

    #[test]
    fn reports_syntax_errors_with_origin() {
        let err =
            rewrite("<mujoco><worldbody></mujoco>", "bad.xml", |_| Ok(Action::Keep)).unwrap_err();
        assert!(err.starts_with("bad.xml:"), "{err}");
    }
}
