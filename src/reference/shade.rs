//! The exact per-pixel shading formula (`../shared/SHADING_NOTES.md`) in `f64`, on the real
//! inputs given: `I = Ia·ka + Il·(kd·cos ψ + ks·cos^n)` per channel, with cos ψ = max(N̂·L, 0)
//! and the specular cosine of the Blinn model, max(N̂·Ĥ, 0) with Ĥ = (L + V)/|L + V|, or of the
//! Phong model, max(2(N̂·L)(N̂·V) − L·V, 0); N̂ = N/|N|; L and V as given (the pipeline's inputs
//! are unit vectors rounded to their formats, and both sides use the same rounded vectors);
//! cos^n by `powf`, with cos^0 = 1. Each channel's exact output is its 8-bit code
//! ⌊255·I + ½⌋ clamped to 0..=255, so an error is a whole number of 8-bit levels.

use serde::{Deserialize, Serialize};

/// Which specular cosine.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Serialize)]
pub enum Model {
    /// cos γ = N̂·Ĥ.
    Blinn,
    /// cos λ = R·V = 2(N̂·L)(N̂·V) − L·V.
    Phong,
}

/// The input ports the formula reads, in argument order (the names the render front end binds).
pub const INPUTS: [&str; 25] = [
    "nx", "ny", "nz", "lx", "ly", "lz", "vx", "vy", "vz", "ka_r", "ka_g", "ka_b", "kd_r", "kd_g",
    "kd_b", "ks_r", "ks_g", "ks_b", "n", "il_r", "il_g", "il_b", "ia_r", "ia_g", "ia_b",
];

/// The output ports, one 8-bit code per channel.
pub const OUTPUTS: [&str; 3] = ["r", "g", "b"];

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// cos ψ and the specular cosine, both clamped at 0. A zero normal, or L = −V in the Blinn
/// model, has no direction; both cosines are 0 there.
pub fn cosines(model: Model, n: [f64; 3], l: [f64; 3], v: [f64; 3]) -> (f64, f64) {
    let length = dot(n, n).sqrt();
    if length == 0.0 {
        return (0.0, 0.0);
    }
    let n = n.map(|c| c / length);
    let nl = dot(n, l);
    let spec = match model {
        Model::Blinn => {
            let h = [l[0] + v[0], l[1] + v[1], l[2] + v[2]];
            let hl = dot(h, h).sqrt();
            if hl == 0.0 {
                0.0
            } else {
                dot(n, h) / hl
            }
        }
        Model::Phong => 2.0 * nl * dot(n, v) - dot(l, v),
    };
    (nl.max(0.0), spec.max(0.0))
}

/// The linear intensity I of each channel (unclamped), from the 25 arguments in [`INPUTS`] order.
pub fn intensities(model: Model, args: &[f64]) -> [f64; 3] {
    let v3 = |i: usize| [args[i], args[i + 1], args[i + 2]];
    let (cos_psi, cos_spec) = cosines(model, v3(0), v3(3), v3(6));
    let n = args[18];
    let spec = super::cos_pow(cos_spec, n);
    std::array::from_fn(|c| {
        let (ka, kd, ks) = (args[9 + c], args[12 + c], args[15 + c]);
        let (il, ia) = (args[19 + c], args[22 + c]);
        ia * ka + il * (kd * cos_psi + ks * spec)
    })
}

/// The 8-bit code of an intensity: ⌊255·I + ½⌋ clamped to 0..=255.
pub fn code(intensity: f64) -> f64 {
    (255.0 * intensity + 0.5).floor().clamp(0.0, 255.0)
}

/// The exact 8-bit code of channel `channel` (0 = r, 1 = g, 2 = b).
pub fn exact_code(model: Model, args: &[f64], channel: usize) -> f64 {
    code(intensities(model, args)[channel])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(n: [f64; 3], l: [f64; 3], v: [f64; 3], shininess: f64) -> Vec<f64> {
        let mut a = Vec::new();
        a.extend(n);
        a.extend(l);
        a.extend(v);
        a.extend([0.2, 0.2, 0.2, 0.5, 0.5, 0.5, 0.4, 0.4, 0.4, shininess]);
        a.extend([1.0, 1.0, 1.0, 0.5, 0.5, 0.5]);
        a
    }

    #[test]
    fn by_hand() {
        // N = L = V = z: cos ψ = 1, cos γ = 1: I = 0.1 + 0.5 + 0.4 = 1 → 255.
        let z = [0.0, 0.0, 1.0];
        let a = args([0.0, 0.0, 0.7], z, z, 1000.0);
        assert!((intensities(Model::Blinn, &a)[0] - 1.0).abs() < 1e-15);
        assert_eq!(exact_code(Model::Phong, &a, 2), 255.0);
        // L at 60° from N, V = N: cos ψ = 1/2; Blinn: H at 30°, cos γ = cos 30°; Phong: R·V =
        // 2·(1/2)·1 − 1/2 = 1/2.
        let s = 3f64.sqrt() / 2.0;
        let l = [s, 0.0, 0.5];
        let a = args(z, l, z, 2.0);
        let blinn = 0.1 + 0.5 * 0.5 + 0.4 * 0.75;
        let phong = 0.1 + 0.5 * 0.5 + 0.4 * 0.25;
        assert!((intensities(Model::Blinn, &a)[1] - blinn).abs() < 1e-12);
        assert!((intensities(Model::Phong, &a)[1] - phong).abs() < 1e-12);
        assert_eq!(
            exact_code(Model::Blinn, &a, 0),
            (255.0 * blinn + 0.5f64).floor()
        );
        // Facing away: only ambient; n = 0 still adds ks·Il (cos^0 = 1) in both models.
        let a = args([0.0, 0.0, -1.0], z, z, 5.0);
        assert!((intensities(Model::Blinn, &a)[0] - 0.1).abs() < 1e-15);
        let a = args([0.0, 0.0, -1.0], z, z, 0.0);
        assert!((intensities(Model::Phong, &a)[0] - 0.5).abs() < 1e-15);
    }

    #[test]
    fn codes_round_half_up_and_clamp() {
        assert_eq!(code(0.0), 0.0);
        assert_eq!(code(1.0 / 510.0), 1.0);
        assert_eq!(code(1.0 / 510.0 - 1e-9), 0.0);
        assert_eq!(code(2.0), 255.0);
        assert_eq!(code(-0.5), 0.0);
    }
}
