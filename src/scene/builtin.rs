//! Scenes compiled into the binary, so that `glint render` runs with no files at hand. Their
//! text is the files under `scenes/`, OBJ files included.

/// A built-in scene.
#[derive(Debug)]
pub struct BuiltinScene {
    /// Name, the file's stem.
    pub name: &'static str,
    /// The scene's RON text.
    pub text: &'static str,
    /// The OBJ files it names: (name as the scene writes it, text).
    pub files: &'static [(&'static str, &'static str)],
}

/// Every built-in scene.
pub const SCENES: &[BuiltinScene] = &[
    BuiltinScene {
        name: "spheres",
        text: include_str!("../../scenes/spheres.ron"),
        files: &[],
    },
    BuiltinScene {
        name: "torus",
        text: include_str!("../../scenes/torus.ron"),
        files: &[("torus.obj", include_str!("../../scenes/torus.obj"))],
    },
    BuiltinScene {
        name: "teapot",
        text: include_str!("../../scenes/teapot.ron"),
        files: &[("teapot.obj", include_str!("../../scenes/teapot.obj"))],
    },
    BuiltinScene {
        name: "backlit",
        text: include_str!("../../scenes/backlit.ron"),
        files: &[("torus.obj", include_str!("../../scenes/torus.obj"))],
    },
];

/// The scene `glint render` renders when none is named: the row of spheres, n from 1 to 1000.
pub const DEFAULT: &str = "spheres";

/// The built-in scene named `name`, with or without its `.ron` extension and folder.
pub fn find(name: &str) -> Option<&'static BuiltinScene> {
    let stem = std::path::Path::new(name).file_stem()?.to_str()?;
    SCENES.iter().find(|b| b.name == stem)
}

/// How errors name a built-in scene's text.
pub fn display_name(builtin: &BuiltinScene) -> String {
    format!("<built-in>/{}.ron", builtin.name)
}

/// The built-in scenes' names, for messages.
pub fn names() -> String {
    SCENES.iter().map(|b| b.name).collect::<Vec<_>>().join(", ")
}
