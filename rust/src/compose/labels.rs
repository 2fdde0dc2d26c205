//! Labels of the searches and their dominance: the label arena (battery vectors stored flat),
//! the per-node dominance lists, and the heap keys.

use std::cmp::Ordering;

use super::network::Composer;
use super::options::RouteObjective;

/// No predecessor / no service (the start label; a node without a best label).
pub(super) const NONE: u32 = u32::MAX;
/// The `via` of a label made by charging.
pub(super) const CHARGE: u32 = u32::MAX - 1;

impl Composer {
    /// Adds a label at `node` unless one there dominates it; removes those it dominates.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn insert(
        &self,
        ar: &mut Arena,
        lists: &mut [Vec<Entry>],
        objective: RouteObjective,
        node: usize,
        pred: u32,
        via: u32,
        t: f64,
        e: f64,
        bat: &[f64],
    ) -> Option<u32> {
        let list = &mut lists[node];
        let geq = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| x >= y);
        let cost_le = |at: f64, ae: f64, bt: f64, be: f64| match objective {
            RouteObjective::Time => at <= bt,
            RouteObjective::Energy => ae <= be && at <= bt,
        };
        // the battery sum is a necessary condition for componentwise >= (rounding is monotone,
        // and every sum is taken in the same order), so it filters before the vector compare
        let sum: f64 = bat.iter().sum();
        for o in list.iter() {
            if o.sum >= sum && cost_le(o.t, o.e, t, e) && geq(ar.battery(o.id), bat) {
                return None;
            }
        }
        let mut k = 0;
        while k < list.len() {
            let o = list[k];
            if sum >= o.sum && cost_le(t, e, o.t, o.e) && geq(bat, ar.battery(o.id)) {
                ar.labels[o.id as usize].alive = false;
                list.swap_remove(k);
            } else {
                k += 1;
            }
        }
        let id = ar.push(node as u32, pred, via, t, e, bat);
        lists[node].push(Entry { t, e, sum, id });
        Some(id)
    }
}

/// A label in a node's dominance list, with what the dominance test reads first.
#[derive(Debug, Clone, Copy)]
pub(super) struct Entry {
    pub(super) t: f64,
    pub(super) e: f64,
    /// Sum of the battery vector (J).
    pub(super) sum: f64,
    pub(super) id: u32,
}

impl Entry {
    pub(super) fn new(ar: &Arena, id: u32) -> Entry {
        let l = &ar.labels[id as usize];
        Entry {
            t: l.t,
            e: l.e,
            sum: ar.battery(id).iter().sum(),
            id,
        }
    }
}

#[derive(Debug, Clone, Copy)]
pub(super) struct Label {
    pub(super) node: u32,
    pub(super) pred: u32,
    /// Service flown to get here, or CHARGE, or NONE for the start.
    pub(super) via: u32,
    pub(super) t: f64,
    pub(super) e: f64,
    pub(super) alive: bool,
}

pub(super) struct Arena {
    pub(super) n: usize,
    pub(super) labels: Vec<Label>,
    pub(super) battery: Vec<f64>,
}

impl Arena {
    pub(super) fn new(n: usize) -> Arena {
        Arena {
            n,
            labels: Vec::new(),
            battery: Vec::new(),
        }
    }

    pub(super) fn push(
        &mut self,
        node: u32,
        pred: u32,
        via: u32,
        t: f64,
        e: f64,
        bat: &[f64],
    ) -> u32 {
        let id = self.labels.len() as u32;
        self.labels.push(Label {
            node,
            pred,
            via,
            t,
            e,
            alive: true,
        });
        self.battery.extend_from_slice(bat);
        id
    }

    #[inline]
    pub(super) fn battery(&self, l: u32) -> &[f64] {
        let k = l as usize * self.n;
        &self.battery[k..k + self.n]
    }
}

/// Min-heap entry on one float key.
#[derive(Debug, Clone, Copy)]
pub(super) struct Key1(pub(super) f64, pub(super) u32);

impl PartialEq for Key1 {
    fn eq(&self, o: &Self) -> bool {
        self.cmp(o) == Ordering::Equal
    }
}
impl Eq for Key1 {}
impl PartialOrd for Key1 {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Key1 {
    fn cmp(&self, o: &Self) -> Ordering {
        o.0.total_cmp(&self.0).then_with(|| o.1.cmp(&self.1))
    }
}

/// Min-heap entry on two float keys (lexicographic), then the label id (older first).
#[derive(Debug, Clone, Copy)]
pub(super) struct Key2(pub(super) f64, pub(super) f64, pub(super) u32);

impl PartialEq for Key2 {
    fn eq(&self, o: &Self) -> bool {
        self.cmp(o) == Ordering::Equal
    }
}
impl Eq for Key2 {}
impl PartialOrd for Key2 {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Key2 {
    fn cmp(&self, o: &Self) -> Ordering {
        o.0.total_cmp(&self.0)
            .then_with(|| o.1.total_cmp(&self.1))
            .then_with(|| o.2.cmp(&self.2))
    }
}
