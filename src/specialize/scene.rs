//! The constraints a scene puts on a shading pipeline's inputs: its covered pixels, rasterised
//! and quantised exactly as `glint render` hands them to the pipeline ([`crate::render::Binding`]
//! and [`crate::render::quantise`]), read port by port. A port whose code is the same on every
//! pixel becomes a constant (one material's n, ka, kd, ks; the light's direction and intensity;
//! the ambient; a distant viewer's V); any other port is narrowed to the codes the pixels hold.
//! A scene of several materials is specialised on what they have in common: a coefficient the
//! materials share is a constant, one they differ in keeps the range they span.

use super::{Bound, Constraints};
use crate::error::{Error, Result};
use crate::netlist::Netlist;
use crate::render::{self, Binding, Rows};
use crate::scene::{self, Scene};
use serde::Serialize;

/// What one input port holds over a scene's covered pixels.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PortOverScene {
    /// The port.
    pub port: String,
    /// Its smallest value over the pixels (the value of its code, as the pipeline sees it).
    pub min: f64,
    /// Its largest.
    pub max: f64,
    /// Whether every pixel gives it the same code.
    pub constant: bool,
}

/// A scene's pixels as a pipeline's rows and the constraints they put on its ports.
#[derive(Clone, Debug)]
pub struct SceneConstraints {
    /// The scene's name.
    pub scene: String,
    /// The covered pixels, as rows of the pipeline's inputs (raster order).
    pub rows: Rows,
    /// Per input port (in the pipeline's order), what the pixels hold.
    pub ports: Vec<PortOverScene>,
    /// Materials the covered pixels use.
    pub materials: Vec<String>,
    /// The constraints to specialise to: a constant for each constant port, else a range; their
    /// origin names the scene.
    pub constraints: Constraints,
}

/// Renders the front end of `scene` and quantises its covered pixels for `net` (the render
/// binding's own path), then reads each port's codes. Errors: a port no scene drives, a material
/// outside a port's range, or a scene that covers no pixel.
pub fn constraints(net: &Netlist, scene: &Scene) -> Result<SceneConstraints> {
    let binding = Binding::new(net)?;
    let frame = scene::front_end(scene);
    let rows = render::quantise(net, &binding, scene, &frame)?;
    if rows.is_empty() {
        return Err(Error::new(format!(
            "scene `{}` covers no pixel: nothing constrains the pipeline's inputs",
            scene.name
        ))
        .in_file(scene.file.clone()));
    }
    let mut used = vec![false; scene.materials.len()];
    for s in &frame.samples {
        used[s.material as usize] = true;
    }
    let materials: Vec<String> = scene
        .materials
        .iter()
        .zip(&used)
        .filter(|(_, &u)| u)
        .map(|(m, _)| m.name.clone())
        .collect();
    let mut ports = Vec::with_capacity(net.inputs.len());
    let mut constraints = Constraints::default();
    for (p, port) in net.inputs.iter().enumerate() {
        let f = port.format;
        let ints = rows
            .codes
            .iter()
            .skip(p)
            .step_by(rows.inputs)
            .map(|&c| f.int_of(c));
        let (lo, hi) = ints.fold((i128::MAX, i128::MIN), |(lo, hi), i| (lo.min(i), hi.max(i)));
        let (min, max) = (f.real_of(f.code_of(lo)), f.real_of(f.code_of(hi)));
        let constant = lo == hi;
        constraints.ports.push((
            port.name.clone(),
            if constant {
                Bound::Const(min)
            } else {
                Bound::Range(min, max)
            },
        ));
        ports.push(PortOverScene {
            port: port.name.clone(),
            min,
            max,
            constant,
        });
    }
    constraints.origin = Some(format!(
        "scene `{}` ({}): the codes its {} covered pixels hand over (materials: {})",
        scene.name,
        scene.file,
        rows.len(),
        materials.join(", ")
    ));
    Ok(SceneConstraints {
        scene: scene.name.clone(),
        rows,
        ports,
        materials,
        constraints,
    })
}
