//! The generators of the shipped meshes: `scenes/torus.obj` and `scenes/teapot.obj` are their
//! output (tests regenerate them and compare, byte for byte).
//!
//! - [`torus_obj`]: a torus about the y axis as a grid of quads, shared vertices, no `vn` (so
//!   that the front end's area-weighted vertex normals are what shades it).
//! - [`teapot_obj`]: the Utah teapot tessellated from Martin Newell's 1975 Bézier patch data
//!   (public domain): 32 bicubic patches over 306 control points, in `teapot.txt` as it is
//!   distributed in Steve Baker's `teaset` (http://www.sjbaker.org/teapot/teaset.tgz; the same
//!   tables, zero-based, are in github.com/markkilgard/opengl4_examples,
//!   tessellation/teapot.cpp). Each patch becomes a grid of quads with the patch's exact normals
//!   (`vn`, the cross product of the two partial derivatives), z up as in the data.

use super::math::{self, Vec3};
use std::fmt::Write;

/// Newell's teapot: "32", 32 lines of 16 one-based control point indices, "306", 306 lines of
/// x,y,z.
const TEAPOT: &str = include_str!("teapot.txt");

/// The OBJ text of a torus of ring radius `major` and tube radius `minor` about the y axis,
/// `around` quads around the ring and `tube` around the tube.
pub fn torus_obj(major: f64, minor: f64, around: usize, tube: usize) -> String {
    let mut out = format!(
        "# glint::scene::generate::torus_obj({major}, {minor}, {around}, {tube}): a torus about \
         the y axis,\n# ring radius {major}, tube radius {minor}; quads, no normals (the front \
         end averages face normals).\n"
    );
    for i in 0..around {
        let theta = std::f64::consts::TAU * i as f64 / around as f64;
        for j in 0..tube {
            let phi = std::f64::consts::TAU * j as f64 / tube as f64;
            let ring = major + minor * phi.cos();
            let p = [ring * theta.cos(), minor * phi.sin(), ring * theta.sin()];
            writeln!(out, "v {} {} {}", fixed6(p[0]), fixed6(p[1]), fixed6(p[2]))
                .expect("to a string");
        }
    }
    let at = |i: usize, j: usize| (i % around) * tube + (j % tube) + 1;
    for i in 0..around {
        for j in 0..tube {
            writeln!(
                out,
                "f {} {} {} {}",
                at(i, j),
                at(i, j + 1),
                at(i + 1, j + 1),
                at(i + 1, j)
            )
            .expect("to a string");
        }
    }
    out
}

/// The teapot's patches (16 control point indices each, from 0) and control points.
pub fn teapot_patches() -> (Vec<[usize; 16]>, Vec<Vec3>) {
    let mut lines = TEAPOT.lines();
    assert_eq!(lines.next(), Some("32"));
    let patches: Vec<[usize; 16]> = (0..32)
        .map(|_| {
            let line = lines.next().expect("32 patch lines");
            let v: Vec<usize> = line
                .split(',')
                .map(|s| s.trim().parse::<usize>().expect("an index") - 1)
                .collect();
            v.try_into().expect("16 indices")
        })
        .collect();
    assert_eq!(lines.next(), Some("306"));
    let points: Vec<Vec3> = lines
        .map(|line| {
            let v: Vec<f64> = line
                .split(',')
                .map(|s| s.trim().parse().expect("a coordinate"))
                .collect();
            [v[0], v[1], v[2]]
        })
        .collect();
    (patches, points)
}

/// `x` with six decimals, never `-0.000000`.
fn fixed6(x: f64) -> String {
    let s = format!("{x:.6}");
    if s == "-0.000000" {
        "0.000000".into()
    } else {
        s
    }
}

/// Cubic Bernstein weights at t, and those of the derivative.
fn bernstein(t: f64) -> ([f64; 4], [f64; 4]) {
    let s = 1.0 - t;
    (
        [s * s * s, 3.0 * s * s * t, 3.0 * s * t * t, t * t * t],
        [
            -3.0 * s * s,
            3.0 * s * s - 6.0 * s * t,
            6.0 * s * t - 3.0 * t * t,
            3.0 * t * t,
        ],
    )
}

/// A patch's point and its (outward, unnormalised) normal at (u, v).
fn patch_at(control: &[Vec3; 16], u: f64, v: f64) -> (Vec3, Vec3) {
    let (bu, du) = bernstein(u);
    let (bv, dv) = bernstein(v);
    let mut p = [0.0; 3];
    let mut pu = [0.0; 3];
    let mut pv = [0.0; 3];
    for i in 0..4 {
        for j in 0..4 {
            let c = control[4 * i + j];
            p = math::add(p, math::scale(c, bu[i] * bv[j]));
            pu = math::add(pu, math::scale(c, du[i] * bv[j]));
            pv = math::add(pv, math::scale(c, bu[i] * dv[j]));
        }
    }
    (p, math::cross(pu, pv))
}

/// The OBJ text of the teapot, each patch a grid of `steps` × `steps` quads with exact normals.
pub fn teapot_obj(steps: usize) -> String {
    let (patches, points) = teapot_patches();
    let mut out = format!(
        "# glint::scene::generate::teapot_obj({steps}): the Utah teapot, Martin Newell's 32 \
         Bezier patches\n# (public domain), each a {steps} x {steps} grid of quads with exact \
         normals; z up.\n"
    );
    let mut faces = String::new();
    let mut base = 1;
    for patch in &patches {
        let control: [Vec3; 16] = patch.map(|i| points[i]);
        for i in 0..=steps {
            for j in 0..=steps {
                let (u, v) = (i as f64 / steps as f64, j as f64 / steps as f64);
                let (p, mut n) = patch_at(&control, u, v);
                // At a patch's degenerate edge (the lid's knob, the bottom's centre) one
                // derivative vanishes: take the normal a little way inside.
                if math::length(n) < 1e-9 {
                    let nudge = |t: f64| if t < 0.5 { t + 1e-4 } else { t - 1e-4 };
                    n = patch_at(&control, nudge(u), nudge(v)).1;
                }
                let n = math::normalize(n).unwrap_or([0.0, 0.0, 1.0]);
                writeln!(out, "v {} {} {}", fixed6(p[0]), fixed6(p[1]), fixed6(p[2]))
                    .expect("to a string");
                writeln!(out, "vn {} {} {}", fixed6(n[0]), fixed6(n[1]), fixed6(n[2]))
                    .expect("to a string");
            }
        }
        let at = |i: usize, j: usize| base + i * (steps + 1) + j;
        for i in 1..=steps {
            for j in 1..=steps {
                let c = [at(i - 1, j - 1), at(i - 1, j), at(i, j), at(i, j - 1)];
                writeln!(
                    faces,
                    "f {0}//{0} {1}//{1} {2}//{2} {3}//{3}",
                    c[0], c[1], c[2], c[3]
                )
                .expect("to a string");
            }
        }
        base += (steps + 1) * (steps + 1);
    }
    out + &faces
}
