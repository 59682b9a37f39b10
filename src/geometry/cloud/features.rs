//! The local and global features of a cloud's points and contact sets, and the analytic
//! quality of a contact set (force closure, the friction margin, the lever of gravity).

use super::CloudSurface;
use super::normals::NORMAL_NEIGHBOURS;
use crate::geometry::Vec3;
use crate::geometry::features::{FeatureScratch, GlobalFeatures, canonical_order};
use crate::geometry::quality::Quality;
use std::sync::OnceLock;

impl CloudSurface {
    /// Local features, row-major: `d_com`, `conv_1..S` (and with `extended`, `d_rel`,
    /// `align_1..S`), as in 2D.
    pub fn local_features(&self) -> Vec<f64> {
        let z = self.points.len();
        let scales = self.settings.scales.len();
        let width = self.settings.local_names().len();
        let mut out = vec![0.0; z * width];
        let c = self.center_of_mass;
        let r = if self.radius > 0.0 { self.radius } else { 1.0 };
        let l = self.length_scale();
        for i in 0..z {
            out[i * width] = (self.points[i] - c).length() / r;
            for (s, f) in self.settings.scales.iter().enumerate() {
                let h = f * l;
                let n = self.normals[1 + s][i];
                out[i * width + 1 + s] = n.dot(self.points[i] - self.means[s][i]) / h;
            }
        }
        if self.settings.extended {
            crate::geometry::features::fill_extended(&mut out, width, scales, |i, s| {
                angle3(-self.normals[1 + s][i], c - self.points[i])
            });
        }
        out
    }

    /// Global features of a contact set, contacts in canonical order.
    pub fn global_features(&self, contacts: &[usize]) -> GlobalFeatures {
        let mut scratch = FeatureScratch::default();
        let mut values = Vec::new();
        self.global_begin(contacts, &mut scratch);
        self.global_finish(contacts, &mut scratch, &mut values);
        GlobalFeatures {
            values,
            order: scratch.order().to_vec(),
        }
    }

    /// Computes every global feature of the set into `scratch` (3D computes them eagerly).
    pub fn global_begin(&self, contacts: &[usize], scratch: &mut FeatureScratch) {
        let scales = self.settings.scales.len();
        let n = contacts.len();
        let radius = if self.radius > 0.0 { self.radius } else { 1.0 };
        let reference = contacts.iter().map(|&i| self.points[i]).sum::<Vec3>() / n.max(1) as f64;
        let d_ref = (self.center_of_mass - reference).length() / radius;
        let mut alphas = vec![0.0; n * scales];
        let mut cosines = vec![0.0; n * scales];
        for (k, &i) in contacts.iter().enumerate() {
            let v = reference - self.points[i];
            let dir = if v.length() <= 1e-9 * radius {
                Vec3::ZERO
            } else {
                v.normalize()
            };
            for s in 0..scales {
                let inward = -self.normals[1 + s][i];
                let slot = k * scales + s;
                if dir == Vec3::ZERO {
                    alphas[slot] = std::f64::consts::FRAC_PI_2;
                    cosines[slot] = 0.0;
                } else {
                    alphas[slot] = angle3(inward, dir);
                    cosines[slot] = inward.dot(dir);
                }
            }
        }
        let mut order = Vec::with_capacity(n);
        canonical_order(&alphas, scales, self.settings.middle_scale(), &mut order);
        scratch.set_eager(d_ref, alphas, cosines, order);
    }

    /// Global feature `f` of the set passed to [`CloudSurface::global_begin`].
    pub fn global_value(&self, scratch: &FeatureScratch, f: usize) -> f64 {
        scratch.eager_value(self.settings.scales.len(), f, false)
    }

    /// cos of global feature `f` when it is an angle (NaN for `d_ref`).
    pub fn global_cos(&self, scratch: &FeatureScratch, f: usize) -> f64 {
        scratch.eager_value(self.settings.scales.len(), f, true)
    }

    /// All global features of the set passed to [`CloudSurface::global_begin`].
    pub fn global_finish(
        &self,
        contacts: &[usize],
        scratch: &mut FeatureScratch,
        values: &mut Vec<f64>,
    ) {
        let width = 1 + contacts.len() * self.settings.scales.len();
        values.clear();
        values.extend((0..width).map(|f| self.global_value(scratch, f)));
    }

    /// The contacts as (point, inward normal).
    pub(super) fn contacts(&self, contacts: &[usize]) -> Vec<(Vec3, Vec3)> {
        contacts
            .iter()
            .map(|&i| (self.points[i], -self.normals[0][i]))
            .collect()
    }

    /// Force closure and ε of a contact set (soft fingers, see [`crate::geometry::quality`]).
    pub fn quality(&self, contacts: &[usize], mu: f64) -> Quality {
        crate::geometry::quality::quality_3d(
            &self.contacts(contacts),
            self.center_of_mass,
            self.radius,
            mu,
        )
    }

    /// Force closure of a contact set, without ε.
    pub fn force_closure(&self, contacts: &[usize], mu: f64) -> bool {
        let w = crate::geometry::quality::wrenches_3d(
            &self.contacts(contacts),
            self.center_of_mass,
            self.radius,
            mu,
        );
        crate::geometry::wrench::force_closure(&w)
    }

    /// Radians the normals of point `i`'s [`NORMAL_NEIGHBOURS`] nearest points turn away from
    /// its own, at most, leaving out those on another sheet (see `spread_of`): how far its
    /// normal is to be trusted. A few degrees on a face or a
    /// smooth surface; near a sharp edge up to the angle between the faces (90° on a box),
    /// whose true normal there is either face's. Within one neighbourhood of such an edge a
    /// contact's cone in [`CloudSurface::robust_force_closure`] narrows to nothing, and the
    /// set fails.
    pub fn normal_spread(&self, i: usize) -> f64 {
        let spreads = self
            .spreads
            .get_or_init(|| (0..self.points.len()).map(|_| OnceLock::new()).collect());
        match spreads.get(i) {
            Some(cell) => *cell.get_or_init(|| self.spread_of(i)),
            None => self.spread_of(i),
        }
    }

    /// [`CloudSurface::normal_spread`], computed. A neighbour whose normal is turned more
    /// than 150° from the point's and the step to which runs more than 30° off the tangent
    /// plane lies on another sheet — the far face of a thin wall, the other side of a
    /// narrow gap — whose normal says nothing of this one's. A neighbour turned over beside
    /// the point on its own sheet (or at the point itself) counts, and so does the other
    /// face at an edge, however sharp, up to 150°.
    pub(super) fn spread_of(&self, i: usize) -> f64 {
        let (p, n) = (self.points[i], self.normals[0][i]);
        let opposed = 150f64.to_radians().cos();
        self.nearest(p, NORMAL_NEIGHBOURS)
            .into_iter()
            .filter_map(|j| {
                let (step, cos) = (self.points[j] - p, n.dot(self.normals[0][j]));
                (cos >= opposed || step.dot(n).abs() <= 0.5 * step.length())
                    .then(|| cos.clamp(-1.0, 1.0).acos())
            })
            .fold(0.0, f64::max)
    }

    /// [`Quality`] as a plan reports it: `force_closure` only when every contact was seen
    /// and [`CloudSurface::robust_force_closure`] holds, and the confidence (see
    /// [`Quality::confidence`]).
    pub fn vouched_quality(&self, contacts: &[usize], mu: f64) -> Quality {
        let mut q = self.quality(contacts, mu);
        q.lever = self.gravity_lever(contacts);
        if !q.force_closure {
            q.confidence = 0.0;
            return q;
        }
        let alpha = mu.atan();
        let known: f64 = contacts
            .iter()
            .map(|&i| {
                let trust = (1.0 - self.normal_spread(i) / alpha).max(0.0);
                if self.is_observed(i) {
                    trust
                } else {
                    0.5 * trust
                }
            })
            .product();
        let known = known.powf(1.0 / contacts.len().max(1) as f64);
        let margin =
            crate::geometry::quality::friction_margin(mu, |m| self.force_closure(contacts, m));
        q.confidence = (known * margin).clamp(0.0, 1.0);
        q.force_closure = contacts.iter().all(|&i| self.is_observed(i))
            && self.robust_force_closure(contacts, mu);
        q
    }

    /// For two contacts, gravity's lever about the line through them (see
    /// [`Quality::lever`]): the center of mass's offset from that line along the direction
    /// perpendicular to both the line and gravity (against the support plane's normal), or
    /// without a support plane its whole distance from the line. `None` for other than two
    /// contacts or two contacts at one point.
    pub fn gravity_lever(&self, contacts: &[usize]) -> Option<f64> {
        let &[a, b] = contacts else {
            return None;
        };
        let (pa, pb) = (self.points[a], self.points[b]);
        let axis = (pb - pa).try_normalize()?;
        let offset = self.center_of_mass - 0.5 * (pa + pb);
        Some(match self.obstacles.support {
            Some(plane) => offset.cross(plane.normal).dot(axis).abs(),
            None => offset.cross(axis).length(),
        })
    }

    /// Whether every contact's friction cone, narrowed by its normal spread, keeps some
    /// width: else [`CloudSurface::robust_force_closure`] is false without a wrench.
    pub fn robust_possible(&self, contacts: &[usize], mu: f64) -> bool {
        contacts
            .iter()
            .all(|&i| mu.atan() - self.normal_spread(i) > 0.0)
    }

    /// Whether a contact set stays force closure when each contact's friction cone is
    /// narrowed by its [`CloudSurface::normal_spread`]: half-angle `atan μ − spread`. A
    /// contact whose spread reaches `atan μ` fails the set: its true normal may lie anywhere
    /// within that spread, so neither a frictionless push along the estimated normal nor any
    /// friction can be counted on there. A set on faces passes as
    /// [`CloudSurface::force_closure`] does; a set relying on an edge's averaged normal fails.
    pub fn robust_force_closure(&self, contacts: &[usize], mu: f64) -> bool {
        if !self.robust_possible(contacts, mu) {
            return false;
        }
        let mut narrowed = Vec::with_capacity(contacts.len());
        for &i in contacts {
            narrowed.push((mu.atan() - self.normal_spread(i)).tan());
        }
        let w = crate::geometry::quality::wrenches_3d_each(
            &self.contacts(contacts),
            self.center_of_mass,
            self.radius,
            |k| narrowed[k],
        );
        crate::geometry::wrench::force_closure(&w)
    }
}

/// Angle in [0, π] between two non-zero vectors (atan2: accurate near 0 and π).
pub(crate) fn angle3(a: Vec3, b: Vec3) -> f64 {
    if a == Vec3::ZERO || b == Vec3::ZERO {
        return 0.0;
    }
    a.cross(b).length().atan2(a.dot(b))
}
