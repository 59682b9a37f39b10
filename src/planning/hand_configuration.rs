//! Step 4: the plugin's IK solutions, chosen by weighted nearest neighbour to the nearest
//! example's joint values; sets tiered by force closure and the lever of gravity.

use super::Planner;
use super::plan::{Contact, Explanation, Grasp, PointFilterOutput, RankedSet, SetSelectionOutput};
use super::set_selection::CANDIDATES_PER_GRASP;
use super::settings::PlannerSettings;
use crate::geometry::Surface;
use crate::hands::{Configuration, JointKind};
use std::collections::BTreeMap;
use std::time::Instant;

/// Sets whose tiers step 4 computes at once, in parallel, past its window: a deadline is
/// checked between chunks.
pub(super) const TIER_CHUNK: usize = 256;

/// Step 4's tier of each reachable set ([`Planner::tier`]), computed at most once per plan.
#[derive(Debug)]
pub struct Tiers(Vec<std::sync::OnceLock<u8>>);

impl Tiers {
    /// Room for `sets` sets' tiers, none computed.
    pub fn new(sets: usize) -> Self {
        Self((0..sets).map(|_| std::sync::OnceLock::new()).collect())
    }
}

/// What steps 1–3 left for step 4, for its searches past the window
/// ([`Planner::search_further`]).
pub(super) struct Found<'s> {
    pub(super) surface: &'s Surface,
    pub(super) filtered: &'s PointFilterOutput,
    /// The reachable sets, n indices each.
    pub(super) sets: &'s [usize],
    pub(super) settings: &'s PlannerSettings,
    pub(super) deadline: Option<Instant>,
    pub(super) tiers: &'s Tiers,
    /// Whether step 3 ran the set tree (the strict pass).
    pub(super) use_tree: bool,
}

impl Planner<'_> {
    /// Step 4: for the best distinct sets, the hand's configurations, the one nearest (joint
    /// weighted) to the nearest example's joint values, its quality and explanation; and,
    /// with `prefer_force_closure`, how many of the grasps are of the first tier
    /// ([`Planner::tier`] 0). `tiers` keeps each set's tier across passes over the same
    /// sets (one [`Tiers`] per plan). Past the window, tiers are computed in parallel chunks
    /// of [`TIER_CHUNK`] sets, then read in rank order, so the grasps are those of a
    /// sequential search (before the deadline); there the first tier is looked for, and a
    /// set whose robust force closure cannot hold ([`Surface::robust_possible`]) is not
    /// tiered — but for a hand that holds only in force closure
    /// ([`Hand::needs_force_closure`]) every set is until `top_k` sets force closure by the
    /// estimated normals are known, and those go before the window's open ones.
    #[allow(clippy::too_many_arguments)]
    pub fn hand_configuration(
        &self,
        surface: &Surface,
        filtered: &PointFilterOutput,
        sets: &[usize],
        selection: &SetSelectionOutput,
        settings: &PlannerSettings,
        deadline: Option<Instant>,
        tiers: &Tiers,
    ) -> (Vec<Grasp>, usize) {
        use rayon::prelude::*;
        let n = self.hand.fingers();
        let min_separation = settings.diversity * self.hand.contact_patch_radius();
        let mut grasps: Vec<Grasp> = Vec::new();
        let mut taken: Vec<&[usize]> = Vec::new();
        // With `prefer_force_closure`, the force-closure sets among the first ones ranked go
        // first, each part in rank order (`require_force_closure` kept only those already);
        // past that window the search goes on, in rank order, for sets of the best tier
        // until `top_k` of them are found or the deadline passes. Each set goes with its tier
        // where it was computed (`None` where the search did not look).
        let searching = settings.prefer_force_closure && !settings.require_force_closure;
        let tier = |c: &RankedSet| {
            *tiers.0[c.set]
                .get_or_init(|| self.tier(surface, &sets[c.set * n..(c.set + 1) * n], settings))
        };
        let mut order: Vec<(Option<u8>, &RankedSet)> =
            selection.ranked.iter().map(|c| (None, c)).collect();
        if searching {
            let window = (CANDIDATES_PER_GRASP * settings.top_k).min(order.len());
            let (head, tail) = order.split_at_mut(window);
            head.par_iter_mut()
                .with_min_len(TIER_CHUNK / 8)
                .for_each(|slot| slot.0 = Some(tier(slot.1)));
            let mut found = head.iter().filter(|h| h.0 == Some(0)).count();
            // Past the window the first tier is looked for: a set whose robust force closure
            // cannot hold (a contact's cone narrowed to nothing) is not tiered. For a hand
            // that holds only in force closure, until `top_k` sets force closure by the
            // estimated normals (tiers 1–3) are known, window and past it, every set is, and
            // those keep their tier, so that they go before the window's open ones (the
            // three-finger hand on a noisy can found none robust, and answered with one the
            // planner itself judged open).
            let closure_hand = self.hand.needs_force_closure();
            let closes = |t: u8| t < 4;
            let mut closed = head.iter().filter(|h| h.0.is_some_and(closes)).count();
            let robust = |c: &RankedSet| {
                surface.robust_possible(&sets[c.set * n..(c.set + 1) * n], settings.mu)
            };
            'search: for chunk in tail.chunks_mut(TIER_CHUNK) {
                if found >= settings.top_k || deadline.is_some_and(|d| Instant::now() >= d) {
                    break;
                }
                let wide = closure_hand && closed < settings.top_k;
                chunk
                    .par_iter()
                    .with_min_len(TIER_CHUNK / 8)
                    .filter(|slot| wide || robust(slot.1))
                    .for_each(|slot| {
                        tier(slot.1);
                    });
                for slot in chunk {
                    if found >= settings.top_k {
                        break 'search;
                    }
                    let wide = closure_hand && closed < settings.top_k;
                    if wide || robust(slot.1) {
                        let t = tier(slot.1);
                        found += usize::from(t == 0);
                        if t == 0 || (wide && closes(t)) {
                            slot.0 = Some(t);
                            closed += usize::from(closes(t));
                        }
                    }
                }
            }
            // By tier in rank order: the first tier (window and past it), then the others
            // (the window's, and past it a closure hand's force-closure ones), then the
            // rest in rank order (stable).
            order.sort_by_key(|slot| slot.0.unwrap_or(u8::MAX));
        }
        let mut first_tier = 0;
        for (tried, (known, cand)) in order.into_iter().enumerate() {
            let contacts = &sets[cand.set * n..(cand.set + 1) * n];
            if grasps.len() >= settings.top_k {
                break;
            }
            // A hand may reject many ranked sets here (the 3D jaw tests its body against the
            // caller's points, step 2 against the thinned ones): past the deadline, answer with
            // what was found.
            if tried % 16 == 15 && deadline.is_some_and(|d| Instant::now() >= d) {
                break;
            }
            if taken
                .iter()
                .any(|t| surface.near_set(contacts, t, min_separation))
            {
                continue;
            }
            let configurations = self.hand.configurations(surface, contacts);
            let Some(configuration) = self.choose_configuration(
                &configurations,
                cand.nearest_example,
                &settings.joint_weights,
            ) else {
                continue;
            };
            grasps.push(Grasp {
                contacts: contacts_of(surface, contacts),
                configuration,
                distance: cand.distance,
                quality: surface.vouched_quality(contacts, settings.mu),
                explanation: self.explanation(
                    surface,
                    filtered,
                    contacts,
                    cand,
                    configurations.len(),
                ),
            });
            taken.push(contacts);
            if searching && known.unwrap_or_else(|| tier(cand)) == 0 {
                first_tier += 1;
            }
        }
        // A grasp the planner vouches for as force closure never ranks below one it does
        // not (stable: each part keeps the rank order).
        grasps.sort_by_key(|g| !g.quality.force_closure);
        (grasps, first_tier)
    }

    /// Why the set of `contacts` (ranked as `cand`) was chosen: the rules of both trees, the
    /// nearest example, with `considered` configurations.
    fn explanation(
        &self,
        surface: &Surface,
        filtered: &PointFilterOutput,
        contacts: &[usize],
        cand: &RankedSet,
        considered: usize,
    ) -> Explanation {
        let width = self.model.features.local_names().len();
        let features = surface.global_features(contacts).values;
        let row = |i: usize| &filtered.features[i * width..(i + 1) * width];
        Explanation {
            point_rules: contacts
                .iter()
                .map(|&i| self.model.point_tree.decision_path(row(i)))
                .collect(),
            point_probabilities: contacts
                .iter()
                .map(|&i| self.model.point_tree.class_probability(row(i), 1))
                .collect(),
            set_rule: self.model.set_tree.decision_path(&features),
            nearest_example: cand.nearest_example,
            distance: cand.distance,
            features,
            configurations_considered: considered,
        }
    }

    /// Step 4 past the window of ranked sets: with fewer grasps than asked, or (with
    /// `prefer_force_closure`, before the deadline) none of the best tier among those
    /// ranked, every admitted set is ranked and looked at again, then every reachable one.
    /// Returns the grasps and whether they came from beyond the set tree.
    pub(super) fn search_further(
        &self,
        found: &Found<'_>,
        mut selection: SetSelectionOutput,
        mut grasps: Vec<Grasp>,
        mut first_tier: usize,
    ) -> (Vec<Grasp>, bool) {
        let Found {
            surface,
            filtered,
            sets,
            settings,
            deadline,
            tiers,
            use_tree,
        } = *found;
        let reachable = sets.len() / self.hand.fingers().max(1);
        let searching = settings.prefer_force_closure && !settings.require_force_closure;
        let in_time = || deadline.is_none_or(|d| Instant::now() < d);
        if !selection.complete
            && (grasps.len() < settings.top_k || (searching && in_time() && first_tier == 0))
        {
            selection = self.select(surface, sets, settings, None, use_tree);
            (grasps, first_tier) = self.hand_configuration(
                surface, filtered, sets, &selection, settings, deadline, tiers,
            );
        }
        if use_tree && searching && selection.admitted < reachable && in_time() && first_tier == 0 {
            let all = self.select(surface, sets, settings, None, false);
            let (wider, wider_first) =
                self.hand_configuration(surface, filtered, sets, &all, settings, deadline, tiers);
            // Kept with grasps of the first tier, or (a hand that holds only in force
            // closure) when its best is force closure by the estimated normals and the
            // admitted sets' best is not.
            let closes = |g: &[Grasp]| {
                g.first().is_some_and(|g| {
                    let set: Vec<usize> = g.contacts.iter().map(|c| c.index).collect();
                    surface.force_closure(&set, settings.mu)
                })
            };
            if wider_first > 0
                || (self.hand.needs_force_closure() && closes(&wider) && !closes(&grasps))
            {
                return (wider, true);
            }
        }
        (grasps, false)
    }

    /// Where step 4 ranks a set with `prefer_force_closure`, best first: 0 force closure
    /// even with each cone narrowed by the normals' spread around its contact
    /// ([`Surface::robust_force_closure`]), 2 force closure, 4 neither; one more when a
    /// two-contact set's gravity lever exceeds `max_lever`.
    pub(super) fn tier(&self, surface: &Surface, set: &[usize], settings: &PlannerSettings) -> u8 {
        let base = if !surface.force_closure(set, settings.mu) {
            4
        } else if matches!(surface, Surface::Contour(_))
            || surface.robust_force_closure(set, settings.mu)
        {
            // A contour's normals are its own: force closure is robust there.
            0
        } else {
            2
        };
        let far = surface
            .gravity_lever(set)
            .is_some_and(|l| l > settings.max_lever);
        base + u8::from(far)
    }

    /// Weighted nearest neighbour over joint values: weight `1 / (1 + d / span)` for a joint at
    /// distance d from the fingertip, revolute joints compared modulo 2π. Without joint values
    /// for the example, the plugin's first solution.
    pub(super) fn choose_configuration(
        &self,
        configurations: &[Configuration],
        example: i64,
        factors: &BTreeMap<String, f64>,
    ) -> Option<Configuration> {
        if self.model.example_joints.is_empty() {
            return configurations.first().cloned();
        }
        let joints = self.hand.joints();
        let span = self.hand.span().max(1e-9);
        let distance = |c: &Configuration, reference: &BTreeMap<String, f64>| -> f64 {
            joints
                .iter()
                .filter_map(|j| {
                    let (a, b) = (c.joints.get(&j.name)?, reference.get(&j.name)?);
                    let mut d = (a - b).abs();
                    if j.kind == JointKind::Revolute {
                        d = d.rem_euclid(std::f64::consts::TAU);
                        d = d.min(std::f64::consts::TAU - d);
                    }
                    let factor = factors.get(&j.name).copied().unwrap_or(1.0)
                        * self.hand.joint_weight(&j.name);
                    Some(factor * d * d / (1.0 + j.distance_to_fingertip / span))
                })
                .sum()
        };
        // Nearest neighbour over every example configuration; the set's own nearest example
        // breaks ties.
        let own = self.model.example_joints.get(&example);
        let cost = |c: &Configuration| -> (f64, f64) {
            let nearest = self
                .model
                .example_joints
                .values()
                .map(|r| distance(c, r))
                .fold(f64::INFINITY, f64::min);
            (nearest, own.map_or(0.0, |r| distance(c, r)))
        };
        configurations
            .iter()
            .map(|c| (cost(c), c))
            .min_by(|a, b| a.0.0.total_cmp(&b.0.0).then(a.0.1.total_cmp(&b.0.1)))
            .map(|(_, c)| c.clone())
    }
}

/// The grasp's contacts at the surface points `contacts`.
fn contacts_of(surface: &Surface, contacts: &[usize]) -> Vec<Contact> {
    contacts
        .iter()
        .map(|&i| Contact {
            index: i,
            input_index: surface.source_index(i),
            point: surface.point(i),
            normal: surface.normal(i),
            observed: surface.is_observed(i),
        })
        .collect()
}
