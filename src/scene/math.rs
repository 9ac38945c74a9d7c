//! Three-vectors in `f64`, the front end's only arithmetic.

/// A point or direction in world coordinates.
pub type Vec3 = [f64; 3];

/// a + b.
pub fn add(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// a − b.
pub fn sub(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// s·a.
pub fn scale(a: Vec3, s: f64) -> Vec3 {
    [a[0] * s, a[1] * s, a[2] * s]
}

/// a·b.
pub fn dot(a: Vec3, b: Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// a × b.
pub fn cross(a: Vec3, b: Vec3) -> Vec3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// |a|.
pub fn length(a: Vec3) -> f64 {
    dot(a, a).sqrt()
}

/// a / |a|, or `None` for a zero (or non-finite) vector.
pub fn normalize(a: Vec3) -> Option<Vec3> {
    let l = length(a);
    (l > 0.0 && l.is_finite()).then(|| scale(a, 1.0 / l))
}

/// The rotation by `degrees` about x, then y, then z, applied to `v`.
pub fn rotate_xyz(v: Vec3, degrees: Vec3) -> Vec3 {
    let [ax, ay, az] = degrees.map(f64::to_radians);
    let (s, c) = ax.sin_cos();
    let v = [v[0], c * v[1] - s * v[2], s * v[1] + c * v[2]];
    let (s, c) = ay.sin_cos();
    let v = [c * v[0] + s * v[2], v[1], -s * v[0] + c * v[2]];
    let (s, c) = az.sin_cos();
    [c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: Vec3, b: Vec3) -> bool {
        (0..3).all(|i| (a[i] - b[i]).abs() < 1e-12)
    }

    #[test]
    fn rotations_turn_the_right_way_in_the_right_order() {
        // Right-handed: +90° about z takes x to y; about x takes y to z; about y takes z to x.
        assert!(close(
            rotate_xyz([1.0, 0.0, 0.0], [0.0, 0.0, 90.0]),
            [0.0, 1.0, 0.0]
        ));
        assert!(close(
            rotate_xyz([0.0, 1.0, 0.0], [90.0, 0.0, 0.0]),
            [0.0, 0.0, 1.0]
        ));
        assert!(close(
            rotate_xyz([0.0, 0.0, 1.0], [0.0, 90.0, 0.0]),
            [1.0, 0.0, 0.0]
        ));
        // x first, then y: y → z (about x) → x (about y).
        assert!(close(
            rotate_xyz([0.0, 1.0, 0.0], [90.0, 90.0, 0.0]),
            [1.0, 0.0, 0.0]
        ));
        assert_eq!(normalize([0.0, 0.0, 0.0]), None);
        assert_eq!(cross([1.0, 0.0, 0.0], [0.0, 1.0, 0.0]), [0.0, 0.0, 1.0]);
    }
}
