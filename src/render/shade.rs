//! The shading formula in `f64`: I = Ia·ka + Il·(kd·cos ψ + ks·cos^n λ), Blinn or Phong.

use crate::scene::math::{self, Vec3};
use crate::scene::{Material, Sample};

pub use crate::reference::shade::Model;

/// The model a pipeline computes: its `Shade` reference's, else Phong when its name says so,
/// else Blinn.
pub fn model_of(net: &crate::netlist::Netlist) -> Model {
    match net.reference.as_ref().map(|r| r.function) {
        Some(crate::reference::Function::Shade(model)) => model,
        _ if net.name.to_ascii_lowercase().contains("phong") => Model::Phong,
        _ => Model::Blinn,
    }
}

/// The exact intensity per channel (before the clamp) at one pixel: N normalised (a zero
/// normal lights nothing), cos ψ = max(N·L, 0), the specular cosine clamped at 0, and
/// cos^n = `powf` with cos^0 = 1.
pub fn shade(model: Model, s: &Sample, m: &Material, ambient: Vec3, light: Vec3) -> [f64; 3] {
    let (cos_psi, cos_spec) = match math::normalize(s.normal) {
        Some(n) => {
            let nl = math::dot(n, s.to_light);
            let spec = match model {
                Model::Blinn => math::normalize(math::add(s.to_light, s.to_eye))
                    .map_or(0.0, |h| math::dot(n, h)),
                Model::Phong => 2.0 * nl * math::dot(n, s.to_eye) - math::dot(s.to_light, s.to_eye),
            };
            (nl.max(0.0), spec.max(0.0))
        }
        None => (0.0, 0.0),
    };
    let power = crate::reference::cos_pow(cos_spec, m.n as f64);
    [0, 1, 2].map(|c| ambient[c] * m.ka[c] + light[c] * (m.kd[c] * cos_psi + m.ks[c] * power))
}
