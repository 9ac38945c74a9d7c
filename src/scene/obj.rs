//! Wavefront OBJ meshes through the `tobj` crate: polygons triangulated, `vn` normals used when
//! every face has them, area-weighted vertex normals otherwise. Face indices are checked first,
//! line by line, so that an index out of range is reported at its line and column.

use super::math::{self, Vec3};
use super::Mesh;
use crate::error::{Error, Pos, Result};

/// Checks every face's `v`/`vt`/`vn` indices against the elements defined before it (negative
/// indices count back from the last one), naming the line and column of the first bad one.
fn check_indices(text: &str, file: &str) -> Result<()> {
    let mut counts = [0i64; 3];
    for (l, line) in text.lines().enumerate() {
        let body = line.split('#').next().unwrap_or("");
        let mut words = body.split_whitespace();
        let Some(key) = words.next() else { continue };
        match key {
            "v" => counts[0] += 1,
            "vt" => counts[1] += 1,
            "vn" => counts[2] += 1,
            "f" | "l" | "p" => {
                let mut column = body.find(key).unwrap_or(0) + key.len();
                let mut corners = 0;
                for word in body[column..].split_whitespace() {
                    let start = column + body[column..].find(word).expect("a word of the line");
                    column = start + word.len();
                    corners += 1;
                    for (k, part) in word.split('/').enumerate().take(3) {
                        if part.is_empty() {
                            continue;
                        }
                        let what = ["vertex", "texture coordinate", "normal"][k];
                        let plural = ["vertices", "texture coordinates", "normals"][k];
                        let at = Pos {
                            line: l + 1,
                            column: start + 1,
                        };
                        let index: i64 = part.parse().map_err(|_| {
                            Error::new(format!("`{word}`: `{part}` is not a {what} index"))
                                .in_file(file)
                                .at(Some(at))
                        })?;
                        let resolved = if index < 0 {
                            counts[k] + 1 + index
                        } else {
                            index
                        };
                        if index == 0 || resolved < 1 || resolved > counts[k] {
                            return Err(Error::new(format!(
                                "`{word}`: {what} index {index} is out of range: {} {} defined before this line",
                                counts[k],
                                if counts[k] == 1 { format!("{what} is") } else { format!("{plural} are") }
                            ))
                            .in_file(file)
                            .at(Some(at)));
                        }
                    }
                }
                if key == "f" && corners < 3 {
                    return Err(Error::new(format!(
                        "a face of {corners} corners: a face needs at least 3"
                    ))
                    .in_file(file)
                    .at(Some(Pos {
                        line: l + 1,
                        column: 1,
                    })));
                }
            }
            _ => {}
        }
    }
    Ok(())
}

/// Reads OBJ text into one mesh (all its objects and groups); `file` names it in errors.
pub fn parse(text: &str, file: &str) -> Result<Mesh> {
    check_indices(text, file)?;
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: false,
        ignore_points: true,
        ignore_lines: true,
    };
    let mut reader = std::io::BufReader::new(text.as_bytes());
    let (models, _) = tobj::load_obj_buf(&mut reader, &options, |_| {
        Err(tobj::LoadError::OpenFileFailed)
    })
    .map_err(|e| Error::new(format!("cannot read the OBJ: {e}")).in_file(file))?;
    let mut mesh = Mesh::default();
    let mut smooth: Vec<bool> = Vec::new();
    for model in &models {
        let m = &model.mesh;
        let base = mesh.positions.len() as u32;
        let normal_base = mesh.normals.len() as u32;
        mesh.positions
            .extend(m.positions.chunks_exact(3).map(|p| [p[0], p[1], p[2]]));
        let has_normals = !m.normals.is_empty() && m.normal_indices.len() == m.indices.len();
        if has_normals {
            for n in m.normals.chunks_exact(3) {
                let n = [n[0], n[1], n[2]];
                mesh.normals.push(math::normalize(n).unwrap_or([0.0; 3]));
            }
        }
        for (t, corners) in m.indices.chunks_exact(3).enumerate() {
            let tri = [0, 1, 2].map(|k| {
                let normal = if has_normals {
                    normal_base + m.normal_indices[3 * t + k]
                } else {
                    u32::MAX
                };
                [base + corners[k], normal]
            });
            mesh.triangles.push(tri);
            smooth.push(!has_normals);
        }
    }
    // Area-weighted vertex normals where the file gives none: the sum of the (unnormalised)
    // cross products of the faces around each vertex.
    if smooth.iter().any(|&s| s) {
        let mut sums = vec![[0.0; 3]; mesh.positions.len()];
        for (tri, _) in mesh.triangles.iter().zip(&smooth).filter(|(_, &s)| s) {
            let p = tri.map(|[v, _]| mesh.positions[v as usize]);
            let face = math::cross(math::sub(p[1], p[0]), math::sub(p[2], p[0]));
            for [v, _] in tri {
                sums[*v as usize] = math::add(sums[*v as usize], face);
            }
        }
        let base = mesh.normals.len() as u32;
        mesh.normals
            .extend(sums.iter().map(|&s| math::normalize(s).unwrap_or([0.0; 3])));
        for (tri, _) in mesh.triangles.iter_mut().zip(&smooth).filter(|(_, &s)| s) {
            for corner in tri.iter_mut() {
                corner[1] = base + corner[0];
            }
        }
    }
    Ok(mesh)
}

/// Places a mesh in the world: scale, then rotate (degrees about x, then y, then z), then
/// translate; normals rotate with it.
pub fn transform(mesh: &mut Mesh, scale: f64, rotate: Vec3, translate: Vec3) {
    for p in &mut mesh.positions {
        *p = math::add(math::rotate_xyz(math::scale(*p, scale), rotate), translate);
    }
    for n in &mut mesh.normals {
        *n = math::rotate_xyz(*n, rotate);
    }
}
