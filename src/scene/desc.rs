//! The scene file: its RON form (these field names are the interface scripts write), parsing
//! with file:line:column errors, and the checks that turn it into a [`Scene`].

use super::math::{self, Vec3};
use super::{obj, Camera, Material, Object, Scene, Shape};
use crate::error::{printable, Error, Pos, Result};
use crate::netlist::locate::{Locator, Step};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// The most pixels an image may have (width × height): 2^26, a 8192 × 8192 image.
pub const MAX_PIXELS: u64 = 1 << 26;

/// The largest scene or OBJ file read.
const MAX_FILE_BYTES: u64 = 1 << 30;

#[derive(Debug, Deserialize)]
#[serde(rename = "Scene", deny_unknown_fields)]
struct SceneDesc {
    width: u64,
    height: u64,
    camera: CameraDesc,
    ambient: Vec3,
    light: LightDesc,
    background: Vec3,
    materials: Vec<MaterialDesc>,
    objects: Vec<ObjectDesc>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct CameraDesc {
    eye: Vec3,
    target: Vec3,
    up: Vec3,
    fov_y: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct LightDesc {
    to_light: Vec3,
    color: Vec3,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct MaterialDesc {
    name: String,
    ka: Vec3,
    kd: Vec3,
    ks: Vec3,
    n: u64,
}

fn one() -> f64 {
    1.0
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
enum ObjectDesc {
    Sphere {
        center: Vec3,
        radius: f64,
        material: String,
    },
    Mesh {
        obj: String,
        material: String,
        #[serde(default = "one")]
        scale: f64,
        #[serde(default)]
        rotate: Vec3,
        #[serde(default)]
        translate: Vec3,
    },
}

/// Reads a text file for the front end, refusing absurd sizes; `what` says what it is.
pub(super) fn read_text(path: &Path, what: &str) -> Result<String> {
    let size = std::fs::metadata(path)
        .map_err(|e| Error::io(path, &format!("read the {what}"), e))?
        .len();
    if size > MAX_FILE_BYTES {
        return Err(Error::new(format!(
            "the {what} is {size} bytes; at most {MAX_FILE_BYTES} (1 GiB) are read"
        ))
        .in_file(path.display().to_string()));
    }
    std::fs::read_to_string(path).map_err(|e| Error::io(path, &format!("read the {what}"), e))
}

/// Loads a scene file, or a built-in scene by name; meshes are read relative to the file.
pub fn load(spec: &str) -> Result<Scene> {
    let path = Path::new(spec);
    if !path.exists() {
        if let Some(b) = super::builtin::find(spec) {
            return parse(b.text, &super::builtin::display_name(b), &Files::Builtin(b));
        }
        return Err(Error::new(format!(
            "no such scene file, and no built-in scene of that name (the built-in scenes are {})",
            super::builtin::names()
        ))
        .in_file(spec.to_string()));
    }
    let text = read_text(path, "scene")?;
    let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
    parse(&text, spec, &Files::Dir(&base))
}

/// Where a scene's OBJ files are found.
#[derive(Clone, Copy, Debug)]
pub enum Files<'a> {
    /// Relative to this folder.
    Dir(&'a PathBuf),
    /// Among a built-in scene's files.
    Builtin(&'a super::builtin::BuiltinScene),
}

impl Files<'_> {
    /// The OBJ `name` refers to: its path as errors show it, and its text.
    fn read(&self, name: &str) -> std::result::Result<(String, String), Error> {
        match self {
            Files::Dir(dir) => {
                let path = dir.join(name);
                let text = read_text(&path, "OBJ file")?;
                Ok((path.display().to_string(), text))
            }
            Files::Builtin(b) => b
                .files
                .iter()
                .find(|(n, _)| *n == name)
                .map(|(n, t)| (format!("<built-in>/{n}"), t.to_string()))
                .ok_or_else(|| Error::new(format!("the built-in scene has no file `{name}`"))),
        }
    }
}

/// Parses and checks scene text; `file` names it in errors, `files` says where its OBJ files
/// are.
pub fn parse(text: &str, file: &str, files: &Files) -> Result<Scene> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let locator = Locator::new(text);
    let desc: SceneDesc = ron::Options::default().from_str(text).map_err(|e| {
        Error::new(message(&e.code)).in_file(file).at(Some(Pos {
            line: e.span.start.line,
            column: e.span.start.col,
        }))
    })?;
    let check = Checker {
        file,
        locator: &locator,
    };
    check.desc(&desc, files)
}

/// serde's wording, made to speak of scenes.
fn message(code: &ron::Error) -> String {
    match code {
        ron::Error::NoSuchStructField {
            expected,
            found,
            outer,
        } => format!(
            "unknown field `{found}`{}: expected one of {}",
            outer
                .as_ref()
                .map(|o| format!(
                    " in `{}`",
                    o.strip_suffix("Desc").unwrap_or(o).to_lowercase()
                ))
                .unwrap_or_default(),
            expected
                .iter()
                .map(|f| format!("`{f}`"))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        ron::Error::NoSuchEnumVariant {
            expected, found, ..
        } => format!(
            "unknown object `{found}`: an object is one of {}",
            expected
                .iter()
                .map(|f| format!("`{f}`"))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        other => other.to_string(),
    }
}

struct Checker<'a> {
    file: &'a str,
    locator: &'a Locator,
}

impl Checker<'_> {
    fn at(&self, path: &[Step], message: String) -> Error {
        Error::new(message)
            .in_file(self.file)
            .at(self.locator.path_pos(path))
    }

    /// A finite vector; `what` names it in the message.
    fn vector(&self, v: Vec3, path: &[Step], what: &str) -> Result<Vec3> {
        if let Some(bad) = v.iter().find(|c| !c.is_finite()) {
            return Err(self.at(
                path,
                format!("{what} has a component {bad}: every number must be finite"),
            ));
        }
        Ok(v)
    }

    /// A finite vector of non-zero length, made unit.
    fn direction(&self, v: Vec3, path: &[Step], what: &str) -> Result<Vec3> {
        let v = self.vector(v, path, what)?;
        math::normalize(v)
            .ok_or_else(|| self.at(path, format!("{what} is a zero-length direction")))
    }

    /// A finite vector of non-negative components.
    fn amounts(&self, v: Vec3, path: &[Step], what: &str) -> Result<Vec3> {
        let v = self.vector(v, path, what)?;
        if let Some(bad) = v.iter().find(|c| **c < 0.0) {
            return Err(self.at(path, format!("{what} has a negative component {bad}")));
        }
        Ok(v)
    }

    fn desc(&self, d: &SceneDesc, files: &Files) -> Result<Scene> {
        use Step::{Field, Index};
        for (field, v) in [("width", d.width), ("height", d.height)] {
            if v == 0 {
                return Err(self.at(
                    &[Field(field)],
                    format!("{field} is 0: an image needs at least one pixel"),
                ));
            }
        }
        let pixels = d.width.saturating_mul(d.height);
        if pixels > MAX_PIXELS {
            return Err(self.at(
                &[Field("width")],
                format!(
                    "{} × {} = {pixels} pixels: at most {MAX_PIXELS} (2^26) are rendered",
                    d.width, d.height
                ),
            ));
        }
        let (width, height) = (d.width as usize, d.height as usize);
        let c = &d.camera;
        let cam_path = |f| [Field("camera"), Field(f)];
        let eye = self.vector(c.eye, &cam_path("eye"), "camera.eye")?;
        let target = self.vector(c.target, &cam_path("target"), "camera.target")?;
        let up = self.direction(c.up, &cam_path("up"), "camera.up")?;
        if !(c.fov_y > 0.0 && c.fov_y < 180.0) {
            return Err(self.at(
                &cam_path("fov_y"),
                format!(
                    "camera.fov_y is {}: it must lie strictly between 0 and 180 degrees",
                    c.fov_y
                ),
            ));
        }
        if math::normalize(math::sub(target, eye)).is_none() {
            return Err(self.at(
                &cam_path("target"),
                "camera.target is the eye itself: a zero-length view direction".into(),
            ));
        }
        let camera = Camera::new(eye, target, up, c.fov_y, width, height).ok_or_else(|| {
            self.at(
                &cam_path("up"),
                "camera.up is parallel to the view direction: the image has no up".into(),
            )
        })?;
        let ambient = self.amounts(d.ambient, &[Field("ambient")], "ambient")?;
        let to_light = self.direction(
            d.light.to_light,
            &[Field("light"), Field("to_light")],
            "light.to_light",
        )?;
        let light = self.amounts(
            d.light.color,
            &[Field("light"), Field("color")],
            "light.color",
        )?;
        let background = self.amounts(d.background, &[Field("background")], "background")?;
        let mut materials: Vec<Material> = Vec::new();
        for (i, m) in d.materials.iter().enumerate() {
            let path = |f| [Field("materials"), Index(i), Field(f)];
            let name = printable(&m.name);
            if materials.iter().any(|o| o.name == m.name) {
                return Err(self.at(&path("name"), format!("material `{name}` is defined twice")));
            }
            let what = |f: &str| format!("material `{name}` {f}");
            if m.n > 1000 {
                return Err(self.at(
                    &path("n"),
                    format!(
                        "{} is {}: the shininess is an integer 0..=1000",
                        what("n"),
                        m.n
                    ),
                ));
            }
            materials.push(Material {
                name: m.name.clone(),
                ka: self.amounts(m.ka, &path("ka"), &what("ka"))?,
                kd: self.amounts(m.kd, &path("kd"), &what("kd"))?,
                ks: self.amounts(m.ks, &path("ks"), &what("ks"))?,
                n: m.n as u32,
            });
        }
        let mut objects = Vec::new();
        for (i, o) in d.objects.iter().enumerate() {
            let path = |f| [Field("objects"), Index(i), Field(f)];
            let material_of = |name: &str| {
                materials
                    .iter()
                    .position(|m| m.name == name)
                    .ok_or_else(|| {
                        let known: Vec<String> = materials
                            .iter()
                            .map(|m| format!("`{}`", printable(&m.name)))
                            .collect();
                        self.at(
                            &path("material"),
                            format!(
                                "object {}: no material `{}` (the scene defines {})",
                                i + 1,
                                printable(name),
                                if known.is_empty() {
                                    "none".to_string()
                                } else {
                                    known.join(", ")
                                }
                            ),
                        )
                    })
            };
            let object = match o {
                ObjectDesc::Sphere {
                    center,
                    radius,
                    material,
                } => {
                    let center = self.vector(*center, &path("center"), "the sphere's center")?;
                    if !(radius.is_finite() && *radius > 0.0) {
                        return Err(self.at(
                            &path("radius"),
                            format!(
                                "object {}: radius {radius}: it must be positive and finite",
                                i + 1
                            ),
                        ));
                    }
                    Object {
                        shape: Shape::Sphere {
                            center,
                            radius: *radius,
                        },
                        material: material_of(material)?,
                    }
                }
                ObjectDesc::Mesh {
                    obj: obj_name,
                    material,
                    scale,
                    rotate,
                    translate,
                } => {
                    let material = material_of(material)?;
                    if !(scale.is_finite() && *scale > 0.0) {
                        return Err(self.at(
                            &path("scale"),
                            format!(
                                "object {}: scale {scale}: it must be positive and finite",
                                i + 1
                            ),
                        ));
                    }
                    let rotate = self.vector(*rotate, &path("rotate"), "the mesh's rotate")?;
                    let translate =
                        self.vector(*translate, &path("translate"), "the mesh's translate")?;
                    let (obj_file, text) = files
                        .read(obj_name)
                        .map_err(|e| self.at(&path("obj"), format!("object {}: {e}", i + 1)))?;
                    let mut mesh = obj::parse(&text, &obj_file)?;
                    obj::transform(&mut mesh, *scale, rotate, translate);
                    Object {
                        shape: Shape::Mesh(mesh),
                        material,
                    }
                }
            };
            objects.push(object);
        }
        Ok(Scene {
            name: Path::new(self.file)
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "scene".into()),
            file: self.file.to_string(),
            width,
            height,
            camera,
            ambient,
            to_light,
            light,
            background,
            materials,
            objects,
        })
    }
}
