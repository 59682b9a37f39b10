//! Real objects as triangle meshes (`tests/data/objects/`): what the real-mesh evaluation
//! samples full clouds and camera views from, and judges grasps on. The planner never sees a
//! mesh: it gets points, as from a sensor; the mesh is the truth.

use crate::geometry::{CloudInput, Vec3};
use crate::rng::SplitMix64;
use parry3d_f64::query::{PointQueryWithLocation, Ray, RayCast};
use parry3d_f64::shape::TriMesh;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// A contact is on the true surface within this distance of the mesh (metres): as for the
/// simulated solids ([`super::TRUTH_TOLERANCE`]).
pub const MESH_TOLERANCE: f64 = super::TRUTH_TOLERANCE;

/// Why a mesh could not be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MeshError {
    /// The file could not be read.
    #[error("{path}: {reason}")]
    Io {
        /// The file.
        path: String,
        /// Why.
        reason: String,
    },
    /// A line of the OBJ text is not what it should be.
    #[error("line {line}: {reason}")]
    Syntax {
        /// 1-based line number.
        line: usize,
        /// Why.
        reason: String,
    },
    /// The mesh has no usable triangle.
    #[error("no triangle with a non-zero area")]
    Empty,
}

/// A real object: its triangles, each with its outward normal, resting on the table z = 0.
#[derive(Debug, Clone)]
pub struct MeshObject {
    /// The file's stem (`ycb_mustard_bottle`).
    pub name: String,
    vertices: Vec<Vec3>,
    triangles: Vec<[u32; 3]>,
    normals: Vec<Vec3>,
    /// Cumulative triangle areas, for area-weighted sampling.
    cumulative: Vec<f64>,
    /// Whether every edge joins two faces (what the tests check).
    #[cfg(test)]
    closed: bool,
    mesh: TriMesh,
    center_of_mass: Vec3,
    radius: f64,
}

/// A cloud of a mesh as the service receives it, with the truth kept beside.
#[derive(Debug, Clone)]
pub struct MeshCloud {
    /// Points (and, when they are known, the center of mass and the camera's position) as a
    /// request carries them.
    pub input: CloudInput,
    /// The true outward normal at each point, before noise.
    pub normals: Vec<[f64; 3]>,
    /// Where the camera was, for a single view.
    pub viewpoint: Option<[f64; 3]>,
}

impl MeshObject {
    /// A box `size` metres across (x, y, z), standing on the table z = 0, centred on
    /// x = y = 0: for tests of the judges.
    ///
    /// # Panics
    /// When a size is not positive.
    pub fn cuboid(name: &str, size: [f64; 3]) -> Self {
        assert!(
            size.iter().all(|s| *s > 0.0),
            "a box's sizes must be positive"
        );
        let [x, y, z] = [size[0] / 2.0, size[1] / 2.0, size[2]];
        let obj = format!(
            "v {n} {n2} 0\nv {x} {n2} 0\nv {x} {y} 0\nv {n} {y} 0\n\
             v {n} {n2} {z}\nv {x} {n2} {z}\nv {x} {y} {z}\nv {n} {y} {z}\n\
             f 1 3 2\nf 1 4 3\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\n\
             f 2 3 7\nf 2 7 6\nf 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8\n",
            n = -x,
            n2 = -y
        );
        Self::from_obj(name, &obj).expect("a box's OBJ text parses")
    }

    /// Parses OBJ text: `v x y z` and `f a b c …` lines (1-based indices, `a/t/n` forms, fans
    /// for polygons); everything else is ignored.
    ///
    /// # Errors
    /// [`MeshError::Syntax`] naming the line, [`MeshError::Empty`].
    pub fn from_obj(name: &str, text: &str) -> Result<Self, MeshError> {
        let mut vertices = Vec::new();
        let mut triangles = Vec::new();
        for (k, line) in text.lines().enumerate() {
            let bad = |reason: String| MeshError::Syntax {
                line: k + 1,
                reason,
            };
            let mut words = line.split_whitespace();
            match words.next() {
                Some("v") => {
                    let xyz: Vec<f64> = words
                        .take(3)
                        .map(|w| w.parse::<f64>().map_err(|e| bad(format!("'{w}': {e}"))))
                        .collect::<Result<_, _>>()?;
                    if xyz.len() != 3 || xyz.iter().any(|c| !c.is_finite()) {
                        return Err(bad("a vertex needs three finite numbers".into()));
                    }
                    vertices.push(Vec3::new(xyz[0], xyz[1], xyz[2]));
                }
                Some("f") => {
                    let ids: Vec<u32> = words
                        .map(|w| {
                            let first = w.split('/').next().unwrap_or_default();
                            match first.parse::<i64>() {
                                Ok(i) if i > 0 && (i as usize) <= vertices.len() => {
                                    Ok((i - 1) as u32)
                                }
                                Ok(i) if i < 0 && i.unsigned_abs() as usize <= vertices.len() => {
                                    Ok((vertices.len() as i64 + i) as u32)
                                }
                                _ => Err(bad(format!("'{w}' is not a vertex index"))),
                            }
                        })
                        .collect::<Result<_, _>>()?;
                    if ids.len() < 3 {
                        return Err(bad("a face needs three vertices".into()));
                    }
                    for j in 1..ids.len() - 1 {
                        triangles.push([ids[0], ids[j], ids[j + 1]]);
                    }
                }
                _ => {}
            }
        }
        Self::new(name, vertices, triangles)
    }

    /// Reads an OBJ file; the name is its stem.
    ///
    /// # Errors
    /// [`MeshError`].
    pub fn load(path: &Path) -> Result<Self, MeshError> {
        let text = std::fs::read_to_string(path).map_err(|e| MeshError::Io {
            path: path.display().to_string(),
            reason: e.to_string(),
        })?;
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        Self::from_obj(&name, &text).map_err(|e| MeshError::Io {
            path: path.display().to_string(),
            reason: e.to_string(),
        })
    }

    fn new(name: &str, vertices: Vec<Vec3>, triangles: Vec<[u32; 3]>) -> Result<Self, MeshError> {
        let mut kept = Vec::with_capacity(triangles.len());
        let mut normals = Vec::with_capacity(triangles.len());
        let mut cumulative = Vec::with_capacity(triangles.len());
        let mut total = 0.0;
        for t in triangles {
            let [a, b, c] = t.map(|i| vertices[i as usize]);
            let n = (b - a).cross(c - a);
            let area = 0.5 * n.length();
            if area <= 1e-14 {
                continue;
            }
            total += area;
            kept.push(t);
            normals.push(n.normalize());
            cumulative.push(total);
        }
        if kept.is_empty() {
            return Err(MeshError::Empty);
        }
        // Each undirected edge: how many triangles use it, and how many more one way than the
        // other.
        let mut edges: HashMap<(u32, u32), (u32, i32)> = HashMap::new();
        for t in &kept {
            for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                let e = edges.entry((a.min(b), a.max(b))).or_default();
                e.0 += 1;
                e.1 += if a < b { 1 } else { -1 };
            }
        }
        #[cfg(test)]
        let closed = edges.values().all(|&(n, _)| n == 2);
        // Every edge used as often in each direction: the triangles bound a volume (a
        // sliver's 4-way edge or a non-manifold seam included), whose centroid the
        // divergence theorem gives; otherwise (a hole, an open rim) the shell's, area
        // weighted.
        let bounds_volume = edges.values().all(|&(_, d)| d == 0);
        let (mut volume, mut moment) = (0.0, Vec3::ZERO);
        let (mut shell, mut area_sum) = (Vec3::ZERO, 0.0);
        for (k, t) in kept.iter().enumerate() {
            let [a, b, c] = t.map(|i| vertices[i as usize]);
            let v = a.dot(b.cross(c)) / 6.0;
            volume += v;
            moment += (a + b + c) * (v / 4.0);
            let area = cumulative[k] - if k == 0 { 0.0 } else { cumulative[k - 1] };
            shell += (a + b + c) * (area / 3.0);
            area_sum += area;
        }
        let center_of_mass = if bounds_volume && volume > 1e-12 {
            moment / volume
        } else {
            shell / area_sum
        };
        let radius = vertices
            .iter()
            .map(|v| (*v - center_of_mass).length())
            .fold(0.0, f64::max);
        let mesh = TriMesh::new(vertices.clone(), kept.clone()).map_err(|_| MeshError::Empty)?;
        Ok(Self {
            name: name.to_string(),
            vertices,
            triangles: kept,
            normals,
            cumulative,
            #[cfg(test)]
            closed,
            mesh,
            center_of_mass,
            radius,
        })
    }

    /// Whether every edge is shared by exactly two triangles.
    #[cfg(test)]
    pub fn is_closed(&self) -> bool {
        self.closed
    }

    /// The vertices.
    pub fn vertices(&self) -> &[Vec3] {
        &self.vertices
    }

    /// The triangles (indices into [`MeshObject::vertices`]), counter-clockwise seen from
    /// outside.
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    /// Triangles kept (non-zero area).
    #[cfg(test)]
    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }

    /// The center of mass: of the solid when the triangles bound a volume (every edge used as
    /// often in each direction), of the shell otherwise.
    pub fn center_of_mass(&self) -> Vec3 {
        self.center_of_mass
    }

    /// Largest distance of a vertex from the center of mass.
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// The bounding box: lowest and highest corner.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        self.vertices.iter().fold(
            (Vec3::splat(f64::INFINITY), Vec3::splat(f64::NEG_INFINITY)),
            |(lo, hi), v| (lo.min(*v), hi.max(*v)),
        )
    }

    /// A point drawn uniformly over the surface, with its triangle's outward normal.
    pub fn sample(&self, rng: &mut SplitMix64) -> (Vec3, Vec3) {
        let total = self.cumulative.last().copied().unwrap_or(0.0);
        let x = rng.range(0.0, total);
        let k = self
            .cumulative
            .partition_point(|&c| c < x)
            .min(self.triangles.len() - 1);
        let [a, b, c] = self.triangles[k].map(|i| self.vertices[i as usize]);
        let (mut u, mut v) = (rng.range(0.0, 1.0), rng.range(0.0, 1.0));
        if u + v > 1.0 {
            (u, v) = (1.0 - u, 1.0 - v);
        }
        (a + (b - a) * u + (c - a) * v, self.normals[k])
    }

    /// `n` points over the whole surface with Gaussian noise of `noise` metres per axis;
    /// the center of mass given when `with_center_of_mass`.
    pub fn full_cloud(
        &self,
        n: usize,
        noise: f64,
        with_center_of_mass: bool,
        rng: &mut SplitMix64,
    ) -> MeshCloud {
        let mut points = Vec::with_capacity(n);
        let mut normals = Vec::with_capacity(n);
        for _ in 0..n {
            let (p, nrm) = self.sample(rng);
            let q = p + jitter(noise, rng);
            points.push(q.to_array());
            normals.push(nrm.to_array());
        }
        self.cloud(points, normals, with_center_of_mass, None)
    }

    /// What a depth camera at `camera`, looking at the object's center, sees of it: rays on
    /// a grid `spacing` metres apart at the object's center, the first surface each meets,
    /// with Gaussian noise of `noise` metres per axis; at most `max_points` of them (a random
    /// subset). A ray that meets the inside of a thin wall (an open mesh) reports the side it
    /// saw, its normal turned towards the camera.
    pub fn view(
        &self,
        camera: Vec3,
        spacing: f64,
        noise: f64,
        max_points: usize,
        with_center_of_mass: bool,
        rng: &mut SplitMix64,
    ) -> MeshCloud {
        let (lo, hi) = self.bounds();
        let target = (lo + hi) * 0.5;
        let forward = (target - camera).normalize();
        let helper = if forward.z.abs() < 0.9 {
            Vec3::Z
        } else {
            Vec3::X
        };
        let right = forward.cross(helper).normalize();
        let up = right.cross(forward);
        // The grid at the target covers the silhouette of the bounding sphere seen from the
        // camera (wider than the sphere itself by its perspective).
        let r = 0.5 * (hi - lo).length();
        let d = (target - camera).length();
        let half = if d > r * 1.0001 {
            d * r / (d * d - r * r).sqrt()
        } else {
            r
        };
        let steps = (half / spacing).ceil() as i64;
        let distance = (target - camera).length();
        let mut seen = Vec::new();
        for i in -steps..=steps {
            for j in -steps..=steps {
                let aim = target + right * (i as f64 * spacing) + up * (j as f64 * spacing);
                let ray = Ray::new(camera, (aim - camera).normalize());
                let Some(t) = self.mesh.cast_local_ray(&ray, 4.0 * distance, true) else {
                    continue;
                };
                let hit = camera + ray.dir * t;
                let (_, (triangle, _)) = self.mesh.project_local_point_and_get_location(hit, false);
                let mut normal = self.normals[triangle as usize];
                if normal.dot(camera - hit) < 0.0 {
                    normal = -normal;
                }
                seen.push((hit, normal));
            }
        }
        rng.shuffle(&mut seen);
        seen.truncate(max_points);
        let (points, normals) = seen
            .into_iter()
            .map(|(p, n)| ((p + jitter(noise, rng)).to_array(), n.to_array()))
            .unzip();
        self.cloud(
            points,
            normals,
            with_center_of_mass,
            Some(camera.to_array()),
        )
    }

    fn cloud(
        &self,
        points: Vec<[f64; 3]>,
        normals: Vec<[f64; 3]>,
        with_center_of_mass: bool,
        viewpoint: Option<[f64; 3]>,
    ) -> MeshCloud {
        MeshCloud {
            input: CloudInput {
                points,
                normals: None,
                center_of_mass: with_center_of_mass.then(|| self.center_of_mass.to_array()),
                viewpoint,
                support: None,
                keep_out: Vec::new(),
            },
            normals,
            viewpoint,
        }
    }

    /// The first surface a ray from `origin` along the unit `dir` meets within `max`
    /// metres (the ray starts outside or inside, and a surface it starts on counts only past
    /// 10 µm): the distance and that triangle's outward normal.
    pub fn cast(&self, origin: Vec3, dir: Vec3, max: f64) -> Option<(f64, Vec3)> {
        let skip = 1e-5;
        let ray = Ray::new(origin + dir * skip, dir);
        let hit = self
            .mesh
            .cast_local_ray_and_get_normal(&ray, max - skip, false)?;
        let normal = self.normals.get(hit.subshape as usize).copied()?;
        Some((hit.time_of_impact + skip, normal))
    }

    /// Whether a box (its pose, its half extents) overlaps the mesh's surface (a box wholly
    /// inside a closed mesh is not seen).
    pub fn box_hits(&self, at: &parry3d_f64::math::Pose, half: Vec3) -> bool {
        let cuboid = parry3d_f64::shape::Cuboid::new(half);
        parry3d_f64::query::intersection_test(
            at,
            &cuboid,
            &parry3d_f64::math::Pose::IDENTITY,
            &self.mesh,
        )
        .is_ok_and(|hit| hit.intersecting)
    }

    /// The point of the mesh nearest to `p`, with the outward normal of its triangle.
    pub fn nearest(&self, p: Vec3) -> (Vec3, Vec3) {
        let (projection, (triangle, _)) = self.mesh.project_local_point_and_get_location(p, false);
        (projection.point, self.normals[triangle as usize])
    }

    /// Where a fingertip meets the real object when it presses at `point` along `-normal`
    /// (the plan's contact and outward normal): it comes from [`MESH_TOLERANCE`] outside
    /// along `normal`, above the table z = 0 the object rests on, and moves along `-normal`
    /// at most twice that (so it meets nothing farther than the tolerance from `point`); the
    /// first face it meets must face it. The point met and that face's outward normal;
    /// `None` when the finger would start below the table or inside the object (the first
    /// face met faces away), or meets nothing — a contact more than the tolerance off the
    /// surface along its normal (on a hidden side the planner made up, say), or turned
    /// inside out on a part thicker than the tolerance. On a wall thinner than the tolerance
    /// the plan's normal says which face the finger comes to, as a robot pressing along it
    /// would; the nearest face, which a point's noise decides there, does not.
    pub fn touched(&self, point: [f64; 3], normal: [f64; 3]) -> Option<(Vec3, Vec3)> {
        let p = Vec3::from_array(point);
        let n = Vec3::from_array(normal).try_normalize()?;
        let start = p + n * MESH_TOLERANCE;
        if start.z < 0.0 {
            return None;
        }
        let ray = Ray::new(start, -n);
        let hit = self
            .mesh
            .cast_local_ray_and_get_normal(&ray, 2.0 * MESH_TOLERANCE, false)?;
        let face = self.normals.get(hit.subshape as usize).copied()?;
        (face.dot(n) > 0.0).then_some((start - n * hit.time_of_impact, face))
    }

    /// Whether contacts (each a point and the plan's outward normal there) make a
    /// force-closure grasp of the real object at friction `mu`, judged where each fingertip
    /// meets the mesh ([`MeshObject::touched`]; a contact that meets none fails), with the
    /// mesh's normals there and its center of mass.
    pub fn force_closure(&self, contacts: &[([f64; 3], [f64; 3])], mu: f64) -> bool {
        let mut on_surface = Vec::with_capacity(contacts.len());
        for &(point, normal) in contacts {
            let Some((at, face)) = self.touched(point, normal) else {
                return false;
            };
            on_surface.push((at, -face));
        }
        let w = crate::geometry::quality::wrenches_3d(
            &on_surface,
            self.center_of_mass,
            self.radius,
            mu,
        );
        crate::geometry::wrench::force_closure(&w)
    }
}

fn jitter(noise: f64, rng: &mut SplitMix64) -> Vec3 {
    Vec3::new(rng.normal(), rng.normal(), rng.normal()) * noise
}

/// `tests/data/objects/` of this checkout.
pub fn objects_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/objects")
}

/// Every `*.obj` of `dir`, by name.
///
/// # Errors
/// [`MeshError`] of the first file that does not read.
pub fn load_objects(dir: &Path) -> Result<Vec<MeshObject>, MeshError> {
    let entries = std::fs::read_dir(dir).map_err(|e| MeshError::Io {
        path: dir.display().to_string(),
        reason: e.to_string(),
    })?;
    let mut paths: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "obj"))
        .collect();
    paths.sort();
    paths.iter().map(|p| MeshObject::load(p)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A closed box, 4 × 6 × 2 cm, resting on z = 0, wound outward.
    fn cuboid() -> MeshObject {
        let v = |x: f64, y: f64, z: f64| format!("v {x} {y} {z}\n");
        let (x, y, z) = (0.02, 0.03, 0.02);
        let mut text: String = [
            (-x, -y, 0.0),
            (x, -y, 0.0),
            (x, y, 0.0),
            (-x, y, 0.0),
            (-x, -y, z),
            (x, -y, z),
            (x, y, z),
            (-x, y, z),
        ]
        .into_iter()
        .map(|(a, b, c)| v(a, b, c))
        .collect();
        text.push_str(
            "f 1 3 2\nf 1 4 3\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\nf 2 3 7\nf 2 7 6\nf 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8\n",
        );
        MeshObject::from_obj("box", &text).unwrap()
    }

    #[test]
    fn a_box_reads_closed_with_its_center_and_outward_normals() {
        let b = cuboid();
        assert!(b.is_closed());
        assert_eq!(b.triangle_count(), 12);
        assert!((b.center_of_mass() - Vec3::new(0.0, 0.0, 0.01)).length() < 1e-12);
        let mut rng = SplitMix64::new(3);
        for _ in 0..200 {
            let (p, n) = b.sample(&mut rng);
            // Outward: moving along the normal leaves the box.
            assert!((p - b.center_of_mass()).dot(n) > 0.0);
            let (q, m) = b.nearest(p + n * 0.001);
            assert!((q - p).length() < 1e-9 && (m - n).length() < 1e-9);
        }
    }

    #[test]
    fn a_camera_above_sees_the_top_and_not_the_bottom() {
        let b = cuboid();
        let mut rng = SplitMix64::new(4);
        let view = b.view(
            Vec3::new(0.0, 0.0, 0.5),
            0.002,
            0.0,
            10_000,
            false,
            &mut rng,
        );
        assert!(view.input.points.len() > 300, "{}", view.input.points.len());
        assert!(view.input.points.iter().all(|p| (p[2] - 0.02).abs() < 1e-9));
        assert!(view.normals.iter().all(|n| n[2] > 0.99));
        assert_eq!(view.viewpoint, Some([0.0, 0.0, 0.5]));
        assert!(view.input.center_of_mass.is_none());
        // From the side and above: the top and one side, never the far side.
        let view = b.view(Vec3::new(0.3, 0.0, 0.3), 0.002, 0.0, 10_000, true, &mut rng);
        assert!(view.normals.iter().all(|n| n[0] > -0.5 && n[2] > -0.5));
        assert!(view.normals.iter().any(|n| n[0] > 0.99));
    }

    #[test]
    fn an_antipodal_pair_holds_and_a_pair_off_the_surface_does_not() {
        let b = cuboid();
        let (x, y) = ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
        let minus = |v: [f64; 3]| v.map(|c| -c);
        assert!(b.force_closure(
            &[([-0.02, 0.0, 0.01], minus(x)), ([0.02, 0.0, 0.01], x)],
            0.5
        ));
        // Two contacts on the same face.
        assert!(!b.force_closure(&[([0.02, -0.01, 0.01], x), ([0.02, 0.01, 0.01], x)], 0.5));
        // Mirrored 1 cm beyond the real face: not on the object.
        assert!(!b.force_closure(
            &[([-0.02, 0.0, 0.01], minus(x)), ([0.03, 0.0, 0.01], x)],
            0.5
        ));
        // Normals turned inside out on a solid: each fingertip would start inside.
        assert!(!b.force_closure(
            &[([-0.02, 0.0, 0.01], x), ([0.02, 0.0, 0.01], minus(x))],
            0.5
        ));
        // 1.5 mm beside the -x face (the nearest face within the tolerance) but pressing
        // along y: its line runs beside the box.
        assert!(!b.force_closure(
            &[([-0.0215, 0.0, 0.01], minus(y)), ([0.02, 0.0, 0.01], x)],
            0.5
        ));
        assert!(b.force_closure(
            &[([-0.0215, 0.0, 0.01], minus(x)), ([0.02, 0.0, 0.01], x)],
            0.5
        ));
    }

    #[test]
    fn a_pinch_across_a_wall_thinner_than_the_tolerance_holds_from_either_side() {
        // A wall 1.2 mm thick standing on the table; two points in its middle, 0.6 mm from
        // both faces, so that the nearest face is the noise's to say. Each fingertip meets
        // the face it presses on.
        let wall = MeshObject::cuboid("wall", [0.0012, 0.06, 0.06]);
        let (out, back) = ([1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]);
        let (a, b) = ([0.0, 0.0, 0.03], [0.0, 0.0, 0.0302]);
        assert!(wall.force_closure(&[(a, out), (b, back)], 0.5));
        assert!(wall.force_closure(&[(a, back), (b, out)], 0.5));
        let (at, face) = wall
            .touched(a, back)
            .expect("a finger from -x meets the wall");
        assert!(
            (at.x + 0.0006).abs() < 1e-9 && face.x < -0.99,
            "{at:?} {face:?}"
        );
        // Both from one side: no closure.
        assert!(!wall.force_closure(&[(a, out), (b, out)], 0.5));
        // A plate lying on the table is not reached from below, however thin.
        let plate = MeshObject::cuboid("plate", [0.06, 0.06, 0.0012]);
        let (up, down) = ([0.0, 0.0, 1.0], [0.0, 0.0, -1.0]);
        let (a, b) = ([0.0, 0.0, 0.0006], [0.0002, 0.0, 0.0006]);
        assert!(plate.touched(a, up).is_some());
        assert!(plate.touched(a, down).is_none());
        assert!(!plate.force_closure(&[(a, up), (b, down)], 0.5));
        // Lifted 5 mm off the table (resting on something else), the pinch holds.
        let mut text = String::new();
        for z in [0.005, 0.0062] {
            for (x, y) in [(-0.03, -0.03), (0.03, -0.03), (0.03, 0.03), (-0.03, 0.03)] {
                text.push_str(&format!("v {x} {y} {z}\n"));
            }
        }
        text.push_str(
            "f 1 3 2\nf 1 4 3\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\n\
             f 2 3 7\nf 2 7 6\nf 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8\n",
        );
        let lifted = MeshObject::from_obj("lifted", &text).expect("the plate's OBJ text parses");
        let (a, b) = ([0.0, 0.0, 0.0056], [0.0002, 0.0, 0.0056]);
        assert!(lifted.force_closure(&[(a, up), (b, down)], 0.5));
    }

    #[test]
    fn bad_obj_text_names_its_line() {
        let err = MeshObject::from_obj("x", "v 0 0 0\nv 1 0 0\nf 1 2 7\n").unwrap_err();
        assert!(matches!(err, MeshError::Syntax { line: 3, .. }), "{err}");
        let err = MeshObject::from_obj("x", "v 0 0 nan\n").unwrap_err();
        assert!(matches!(err, MeshError::Syntax { line: 1, .. }), "{err}");
        assert_eq!(
            MeshObject::from_obj("x", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n").unwrap_err(),
            MeshError::Empty
        );
    }

    #[test]
    fn the_committed_objects_all_read() {
        let objects = load_objects(&objects_dir()).unwrap();
        assert_eq!(objects.len(), 25);
        for o in &objects {
            let (lo, hi) = o.bounds();
            assert!(lo.z.abs() < 1e-4, "{} does not rest on z = 0", o.name);
            assert!((hi - lo).max_element() < 0.4, "{}", o.name);
            assert!(o.center_of_mass().z > 0.0, "{}", o.name);
        }
    }
}
