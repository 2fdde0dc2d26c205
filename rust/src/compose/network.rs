//! The network and its pricing: a [`Composer`] is built once from an energy model, the network's
//! services and wind, the stations and the [`Options`]: per service its formation, per-drone and
//! swarm energy and travel time; the CSR adjacency both ways; per node the least energy each drone
//! needs to reach a station.

use crate::energy::EnergyModel;
use crate::error::{bad_element, bad_param, Cancel, CoreError};
use crate::select::{best_formation, fixed_choice, Mode, Services};
use crate::wind::UNSAFE_WIND_MPS;

use super::bounds::{Scratch, StationGraphCell};
use super::labels::{CHARGE, NONE};
use super::options::Options;
use super::rotation::Rotation;
use super::schedule::{schedule_with_limit, MAKESPAN_NODE_LIMIT};

/// The network and its wind, as arrays of directed services (node indices `0..n_nodes`).
#[derive(Debug, Clone, Copy)]
pub struct Network<'a> {
    pub n_nodes: usize,
    pub u: &'a [i64],
    pub v: &'a [i64],
    pub length_m: &'a [f64],
    /// Wind speed that drives the aerodynamic term (m/s); >= 13.8 m/s is unsafe.
    pub wind_mps: &'a [f64],
    pub wind_dir: &'a [i64],
}

/// Charging stations per node: number of pads (0 = none) and charge power per pad (W).
#[derive(Debug, Clone, Copy)]
pub struct Stations<'a> {
    pub pads: &'a [i64],
    pub power_w: &'a [f64],
}

/// A network, its wind, stations, a swarm and the [`Options`], prepared once for many queries.
/// Immutable after construction (the station graph is a cache, built on first use).
#[derive(Debug, Clone)]
pub struct Composer {
    pub(super) n_nodes: usize,
    pub(super) n_drones: usize,
    pub(super) n_services: usize,
    pub(super) u: Vec<u32>,
    pub(super) v: Vec<u32>,
    /// Forward CSR: services leaving each node, in service order.
    pub(super) indptr: Vec<usize>,
    pub(super) adj: Vec<u32>,
    /// The flyable services by end node, with their weights laid out in that order, for the
    /// reverse Dijkstras (contiguous reads; `Reverse`).
    pub(super) rev: Reverse,
    /// Travel time per service (s).
    pub(super) time_s: Vec<f64>,
    /// Per-drone energy per service (J), services x drones; NaN for unsafe wind.
    pub(super) drone_j: Vec<f64>,
    /// Swarm energy per service (J); NaN for unsafe wind.
    pub(super) energy_j: Vec<f64>,
    /// Formation per service; -1 for unsafe wind.
    pub(super) formation: Vec<i8>,
    /// Safe wind.
    pub(super) safe: Vec<bool>,
    /// Safe and flyable by every drone from a full battery (the only services the search uses).
    pub(super) flyable: Vec<bool>,
    pub(super) pads: Vec<u32>,
    pub(super) power_w: Vec<f64>,
    /// Energy above the reserve at the start, `(b_i - r_i) C` (J).
    pub(super) start_j: Vec<f64>,
    /// Energy above the reserve when full, `(1 - r_i) C` (J).
    pub(super) full_j: Vec<f64>,
    /// Reserve `r_i C` (J), to report absolute battery levels.
    pub(super) reserve_j: Vec<f64>,
    /// The formation Fixed chose (-1 when none / Adaptive).
    pub(super) fixed_formation: i64,
    /// The options it was built with (`max_labels`, `station_graph_max_entries` are read from
    /// here by the search and the station graph).
    pub(super) options: Options,
    /// Use the stop-aware bounds of the station graph (`bounds.rs`; always true outside the unit
    /// tests). Off, the search is the same exact search with the weaker bounds only (for
    /// cross-checks).
    pub(super) stop_bounds: bool,
    /// Node budget of a charge schedule beyond 8 jobs (`MAKESPAN_NODE_LIMIT`; lowered by the
    /// unit tests to exercise the unproven case).
    pub(super) makespan_limit: usize,
    /// Per node and drone, the least energy that drone needs to reach any station (J).
    pub(super) station_j: Vec<f64>,
    /// Per node, the least travel time to any station (s; 0 at a station).
    pub(super) station_t: Vec<f64>,
    /// Largest charge power and pad count over the stations (for the lower bounds).
    pub(super) max_power_w: f64,
    pub(super) max_pads: usize,
    /// Lower-bound legs between stations, built on first use (see `bounds.rs`).
    pub(super) station_graph: StationGraphCell,
    /// Rotation in flight (`Assignment::Best`; None for `Fixed`): the bounds then use each
    /// drone's cheapest position, and the searches may reassign positions (`rotation.rs`).
    pub(super) rot: Option<Box<Rotation>>,
    /// The composer's own numbering of the nodes ([`Composer::new_ordered`]): `node_in[x]` is
    /// the internal index of the caller's node `x`, `node_of[k]` the caller's node of internal
    /// index `k`; both empty when the numberings are the same. Every array above is in the
    /// internal numbering; the queries translate at the boundary (`query.rs`).
    pub(super) node_in: Vec<u32>,
    pub(super) node_of: Vec<u32>,
    /// The lanes `(drone, lambda)` of the Lagrangian bounds (`lagrange.rs`; empty: none, as with
    /// rotation, or off for cross-checks).
    pub(super) lag_lanes: Vec<(usize, f64)>,
    /// The network's travel time over its mean drone energy (s/J, `lagrange.rs`): the scale of
    /// the energy lanes in the order of the target's search (`Composer::target_lanes`).
    pub(super) energy_unit: f64,
    /// Per reverse edge, the weights of the Lagrangian lanes (`Composer::lag_weights`,
    /// `lag_w[r * L + l]`).
    pub(super) lag_w: Vec<f64>,
    /// The same with each edge's travel time first (`[r * (L + 1)]`, then the lanes): the
    /// weights of a target's search that shares the travel time's (`Composer::target_lanes`),
    /// built by the first such search (small cities; none on Porto).
    pub(super) lag_tw: std::sync::OnceLock<Vec<f64>>,
    /// Per node, its parent in the pendant trees no optimal walk needs to enter (`pendant.rs`),
    /// NONE for the others; empty: no pruning (for cross-checks).
    pub(super) pendant: Vec<u32>,
    /// Per service, the next service of its chain (`pendant.rs`, `chain_next`), NONE when it
    /// ends at no chain node; empty: no chains (for cross-checks).
    pub(super) chain: Vec<u32>,
}

/// The per-service arrays of a [`Composer`] (borrowed).
#[derive(Debug, Clone, Copy)]
pub struct ServiceArrays<'a> {
    /// Formation per service; -1 for unsafe wind.
    pub formation: &'a [i8],
    /// Swarm energy per service (J); NaN for unsafe wind.
    pub energy_j: &'a [f64],
    /// Travel time per service (s).
    pub travel_s: &'a [f64],
    /// Safe wind.
    pub safe: &'a [bool],
    /// Safe and flyable by every drone from a full battery.
    pub flyable: &'a [bool],
    /// Per-drone energy per service (J), services x drones, row-major; NaN for unsafe wind.
    pub drone_energy_j: &'a [f64],
}

fn check_len(
    arg: &'static str,
    len: usize,
    expected: usize,
    other: &'static str,
) -> Result<(), CoreError> {
    if len != expected {
        return Err(CoreError::LengthMismatch {
            arg,
            len,
            expected,
            other,
        });
    }
    Ok(())
}

/// The internal numbering of [`Composer::new_ordered`], checked: `(node_in, node_of)`, both
/// empty for the caller's own numbering (None, or the identity).
fn numbering(order: Option<&[i64]>, nn: usize) -> Result<(Vec<u32>, Vec<u32>), CoreError> {
    let Some(order) = order else {
        return Ok((vec![], vec![]));
    };
    check_len("node_order", order.len(), nn, "node_ids")?;
    let mut node_in = vec![NONE; nn];
    for (k, &x) in order.iter().enumerate() {
        if x < 0 || x as usize >= nn {
            return Err(CoreError::BadNode {
                arg: "node_order",
                index: Some(k),
                node: x,
                n_nodes: nn,
            });
        }
        if node_in[x as usize] != NONE {
            return Err(bad_element(
                "node_order",
                k,
                format!(
                    "= {x}: node listed twice (node_order must be a permutation of 0..n_nodes)"
                ),
            ));
        }
        node_in[x as usize] = k as u32;
    }
    if order.iter().enumerate().all(|(k, &x)| x as usize == k) {
        return Ok((vec![], vec![]));
    }
    Ok((node_in, order.iter().map(|&x| x as u32).collect()))
}

/// The flyable services in reverse adjacency order (by end node `v`, then service index), with
/// their start node and weights copied into that order: a reverse Dijkstra then reads one
/// contiguous range per node. Edge `r` of node `x` is `indptr[x]..indptr[x + 1]`.
#[derive(Debug, Clone)]
pub(super) struct Reverse {
    pub(super) indptr: Vec<usize>,
    /// Start node `u` of the service.
    pub(super) from: Vec<u32>,
    /// The service index.
    pub(super) svc: Vec<u32>,
    /// Travel time (s) and swarm energy (J).
    pub(super) time: Vec<f64>,
    pub(super) energy: Vec<f64>,
    /// Per drone `i`, its energy (J): `drone[i * m + r]` (`m` edges).
    drone: Vec<f64>,
    /// Per reverse edge, its weights side by side for the searches over several at once
    /// (`Composer::target_lanes`, `region.rs`): the travel time, drones `0..n`, the swarm's
    /// energy, `side[r * (n + 2)..(r + 1) * (n + 2)]`.
    pub(super) side: Vec<f64>,
}

impl Reverse {
    #[allow(clippy::too_many_arguments)]
    pub(super) fn new(
        nn: usize,
        n: usize,
        rindptr: &[usize],
        radj: &[u32],
        u: &[u32],
        flyable: &[bool],
        time_s: &[f64],
        energy_j: &[f64],
        drone_j: &[f64],
    ) -> Reverse {
        let mut indptr = Vec::with_capacity(nn + 1);
        indptr.push(0);
        let mut svc = Vec::new();
        for x in 0..nn {
            svc.extend(
                radj[rindptr[x]..rindptr[x + 1]]
                    .iter()
                    .copied()
                    .filter(|&s| flyable[s as usize]),
            );
            indptr.push(svc.len());
        }
        let m = svc.len();
        let mut drone = vec![0.0; n * m];
        for (r, &s) in svc.iter().enumerate() {
            for i in 0..n {
                drone[i * m + r] = drone_j[s as usize * n + i];
            }
        }
        let mut side = Vec::with_capacity(m * (n + 2));
        for &s in &svc {
            let s = s as usize;
            side.push(time_s[s]);
            side.extend_from_slice(&drone_j[s * n..(s + 1) * n]);
            side.push(energy_j[s]);
        }
        Reverse {
            indptr,
            side,
            from: svc.iter().map(|&s| u[s as usize]).collect(),
            time: svc.iter().map(|&s| time_s[s as usize]).collect(),
            energy: svc.iter().map(|&s| energy_j[s as usize]).collect(),
            svc,
            drone,
        }
    }

    /// Drone `i`'s energy per reverse edge (J).
    #[inline]
    pub(super) fn drone(&self, i: usize) -> &[f64] {
        let m = self.svc.len();
        &self.drone[i * m..(i + 1) * m]
    }
}

pub(super) fn csr(n_nodes: usize, keys: &[u32]) -> (Vec<usize>, Vec<u32>) {
    let mut indptr = vec![0usize; n_nodes + 1];
    for &k in keys {
        indptr[k as usize + 1] += 1;
    }
    for i in 0..n_nodes {
        indptr[i + 1] += indptr[i];
    }
    let mut fill = indptr.clone();
    let mut adj = vec![0u32; keys.len()];
    for (s, &k) in keys.iter().enumerate() {
        adj[fill[k as usize]] = s as u32;
        fill[k as usize] += 1;
    }
    (indptr, adj)
}

impl Composer {
    /// Checks the network and stations against the model (every error names the argument and
    /// the first bad index) and prices every service.
    pub fn new(
        model: &EnergyModel,
        net: &Network,
        stations: &Stations,
        options: Options,
    ) -> Result<Composer, CoreError> {
        Composer::new_cancellable(model, net, stations, options, &Cancel::new())
    }

    /// [`Composer::new`], stopped by `cancel` (checked between its passes): `Err(Cancelled)`.
    /// The caller's arrays are copied first and only the copies are checked and used, so a
    /// buffer that changes meanwhile (another thread writing into it) can never let an unchecked
    /// value through.
    pub fn new_cancellable(
        model: &EnergyModel,
        net: &Network,
        stations: &Stations,
        options: Options,
        cancel: &Cancel,
    ) -> Result<Composer, CoreError> {
        Composer::new_ordered(model, net, stations, options, None, cancel)
    }

    /// [`Composer::new_cancellable`] with the nodes numbered internally in `order` (a
    /// permutation of `0..n_nodes`: `order[k]` is the node numbered `k`; None: as given).
    ///
    /// The numbering changes no answer, only where in memory the searches find a node's data:
    /// nodes close on the map numbered close together (a space-filling curve over their
    /// coordinates, as `sdaas_fast.routing.Planner` passes) keep a search's working set in
    /// fewer cache lines. Queries take and return the caller's node indices.
    pub fn new_ordered(
        model: &EnergyModel,
        net: &Network,
        stations: &Stations,
        options: Options,
        order: Option<&[i64]>,
        cancel: &Cancel,
    ) -> Result<Composer, CoreError> {
        let order = order.map(<[i64]>::to_vec);
        let (u, v) = (net.u.to_vec(), net.v.to_vec());
        let (length_m, wind_mps, wind_dir) = (
            net.length_m.to_vec(),
            net.wind_mps.to_vec(),
            net.wind_dir.to_vec(),
        );
        let (pads, power_w) = (stations.pads.to_vec(), stations.power_w.to_vec());
        let net = &Network {
            n_nodes: net.n_nodes,
            u: &u,
            v: &v,
            length_m: &length_m,
            wind_mps: &wind_mps,
            wind_dir: &wind_dir,
        };
        let stations = &Stations {
            pads: &pads,
            power_w: &power_w,
        };
        cancel.check()?;
        let swarm = model.swarm();
        let ns = net.u.len();
        let nn = net.n_nodes;
        let n = model.n_drones;
        if nn >= NONE as usize || ns >= CHARGE as usize {
            return Err(bad_param(
                "skyway",
                "too many nodes or services (limit 2^32 - 2)",
            ));
        }
        check_len("v", net.v.len(), ns, "u")?;
        check_len("length_m", net.length_m.len(), ns, "u")?;
        check_len("wind_speed", net.wind_mps.len(), ns, "u")?;
        check_len("wind_dir", net.wind_dir.len(), ns, "u")?;
        check_len("stations.pads", stations.pads.len(), nn, "node_ids")?;
        check_len(
            "stations.charge_power_w",
            stations.power_w.len(),
            nn,
            "node_ids",
        )?;
        for (arg, a) in [("u", net.u), ("v", net.v)] {
            if let Some(i) = a.iter().position(|&x| x < 0 || x as usize >= nn) {
                return Err(CoreError::BadNode {
                    arg,
                    index: Some(i),
                    node: a[i],
                    n_nodes: nn,
                });
            }
        }
        for (arg, a, rule) in [
            (
                "length_m",
                net.length_m,
                "lengths must be finite and >= 0 (m)",
            ),
            (
                "wind_speed",
                net.wind_mps,
                "wind speeds must be finite and >= 0 (m/s)",
            ),
        ] {
            if let Some(i) = a.iter().position(|x| !(x.is_finite() && *x >= 0.0)) {
                return Err(CoreError::BadValue {
                    arg,
                    index: i,
                    value: a[i],
                    rule,
                });
            }
        }
        let nd = model.n_directions as i64;
        if let Some(i) = net.wind_dir.iter().position(|&c| c < 0 || c >= nd) {
            return Err(CoreError::BadCode {
                arg: "wind_dir",
                index: i,
                code: net.wind_dir[i],
                n: model.n_directions,
            });
        }
        for i in 0..nn {
            let k = stations.pads[i];
            if !(0..=1_000_000).contains(&k) {
                return Err(bad_element(
                    "stations.pads",
                    i,
                    format!("= {k}: pads must be in 0..=1000000"),
                ));
            }
            let p = stations.power_w[i];
            if k > 0 && !(p.is_finite() && p > 0.0) {
                return Err(bad_element(
                    "stations.charge_power_w",
                    i,
                    format!("= {p}: a station (pads > 0) needs a finite charge power > 0 (W)"),
                ));
            }
        }
        let rule = options;
        if let Some(f) = rule.fixed_formation() {
            if f >= model.n_formations {
                return Err(bad_param(
                    "formation",
                    format!("index {f} out of range 0..{}", model.n_formations),
                ));
            }
        }
        let fixed = match rule.mode() {
            Mode::Adaptive => None,
            Mode::Fixed => match rule.fixed_formation() {
                Some(f) => Some(f as i64),
                None => {
                    let s = Services {
                        length_m: net.length_m,
                        wind_mps: net.wind_mps,
                        wind_dir: net.wind_dir,
                    };
                    Some(fixed_choice(model, &s, rule.formation_objective()).formation)
                }
            },
        };
        let cap = swarm.capacity_j();
        let full_j: Vec<f64> = (0..n).map(|i| (1.0 - swarm.reserve[i]) * cap).collect();
        let reserve_j: Vec<f64> = (0..n).map(|i| swarm.reserve[i] * cap).collect();
        let mut time_s = vec![0.0; ns];
        let mut drone_j = vec![f64::NAN; ns * n];
        let mut energy_j = vec![f64::NAN; ns];
        let mut formation = vec![-1i8; ns];
        let mut safe = vec![false; ns];
        let mut flyable = vec![false; ns];
        for k in 0..ns {
            if k % 65_536 == 0 {
                cancel.check()?;
            }
            let t = net.length_m[k] / model.speed_mps;
            time_s[k] = t;
            let w = net.wind_mps[k];
            if w >= UNSAFE_WIND_MPS {
                continue;
            }
            let f = match fixed {
                Some(f) if f < 0 => continue,
                Some(f) => f as usize,
                None => {
                    let d = net.wind_dir[k] as usize;
                    best_formation(
                        model,
                        rule.formation_objective(),
                        d,
                        t,
                        model.wind_factor(w),
                    )
                }
            };
            let d = net.wind_dir[k] as usize;
            let s = model.wind_factor(w);
            safe[k] = true;
            formation[k] = f as i8;
            energy_j[k] = model.swarm_energy(f, d, t, s);
            let mut ok = true;
            for i in 0..n {
                let e = model.drone_energy(f, d, i, t, s);
                drone_j[k * n + i] = e;
                ok &= e <= full_j[i];
            }
            flyable[k] = ok;
        }
        let (node_in, node_of) = numbering(order.as_deref(), nn)?;
        let inside = |x: i64| -> u32 {
            match node_in.is_empty() {
                true => x as u32,
                false => node_in[x as usize],
            }
        };
        // per node, in the internal numbering
        let by_node = |xs: &[i64]| -> Vec<u32> {
            let mut out = vec![0u32; nn];
            for (x, &k) in xs.iter().enumerate() {
                out[inside(x as i64) as usize] = k as u32;
            }
            out
        };
        let pads = by_node(stations.pads);
        let mut power_w = vec![0.0; nn];
        for (x, &p) in stations.power_w.iter().enumerate() {
            power_w[inside(x as i64) as usize] = p;
        }
        let u: Vec<u32> = net.u.iter().map(|&x| inside(x)).collect();
        let v: Vec<u32> = net.v.iter().map(|&x| inside(x)).collect();
        let (indptr, adj) = csr(nn, &u);
        let (rindptr, radj) = csr(nn, &v);
        let rot = match rule.assignment() {
            crate::assign::Assignment::Fixed => None,
            crate::assign::Assignment::Best => {
                cancel.check()?;
                Some(Box::new(Rotation::new(
                    model,
                    &formation,
                    &time_s,
                    net.wind_mps,
                    net.wind_dir,
                    &full_j,
                    &reserve_j,
                )))
            }
        };
        // the bounds' services and weights: with rotation, every service some assignment can
        // fly, and each drone's cheapest position (a lower bound under every assignment)
        let (bound_fly, bound_j) = match &rot {
            None => (&flyable, &drone_j),
            Some(r) => (&r.flyable, &r.bound_j),
        };
        let rev = Reverse::new(
            nn, n, &rindptr, &radj, &u, bound_fly, &time_s, &energy_j, bound_j,
        );
        let mut c = Composer {
            n_nodes: nn,
            n_drones: n,
            n_services: ns,
            u,
            v,
            indptr,
            adj,
            rev,
            time_s,
            drone_j,
            energy_j,
            formation,
            safe,
            flyable,
            pads,
            power_w,
            start_j: model.available_j.clone(),
            full_j,
            reserve_j,
            fixed_formation: fixed.unwrap_or(-1),
            options,
            stop_bounds: true,
            makespan_limit: MAKESPAN_NODE_LIMIT,
            station_j: vec![],
            station_t: vec![],
            max_power_w: 0.0,
            max_pads: 0,
            station_graph: Default::default(),
            rot,
            node_in,
            node_of,
            lag_lanes: Vec::new(),
            energy_unit: 1.0,
            lag_w: Vec::new(),
            lag_tw: std::sync::OnceLock::new(),
            pendant: Vec::new(),
            chain: Vec::new(),
        };
        let station: Vec<bool> = (0..nn).map(|x| c.is_station(x)).collect();
        c.pendant = super::pendant::pendant_parents(nn, &c.u, &c.v, &station);
        c.chain = super::pendant::chain_next(nn, &c.u, &c.v, &station, &c.pendant);
        // per drone, the least energy to reach any station (0 at a station)
        let zero: Vec<(usize, f64)> = (0..nn)
            .filter(|&x| c.is_station(x))
            .map(|x| (x, 0.0))
            .collect();
        let mut station_j = vec![f64::INFINITY; nn * n];
        for i in 0..n {
            cancel.check()?;
            let d = c.reverse_multi(&zero, |r| c.rev.drone(i)[r]);
            for x in 0..nn {
                station_j[x * n + i] = d[x];
            }
        }
        c.station_j = station_j;
        c.station_t = c.reverse_multi(&zero, |r| c.rev.time[r]);
        (c.energy_unit, c.lag_lanes) = c.lagrange_lanes();
        c.lag_w = c.lag_weights(&c.lag_lanes, false);
        for x in 0..nn {
            if c.is_station(x) {
                c.max_power_w = c.max_power_w.max(c.power_w[x]);
                c.max_pads = c.max_pads.max(c.pads[x] as usize);
            }
        }
        Ok(c)
    }
}

/// The composer's sizes, arrays and per-node helpers.
impl Composer {
    pub fn n_nodes(&self) -> usize {
        self.n_nodes
    }
    pub fn n_drones(&self) -> usize {
        self.n_drones
    }
    pub fn n_services(&self) -> usize {
        self.n_services
    }
    /// The formation Fixed chose for the whole trip (-1: Adaptive, or no service with safe wind).
    pub fn fixed_formation(&self) -> i64 {
        self.fixed_formation
    }
    /// The options it was built with.
    pub fn options(&self) -> &Options {
        &self.options
    }
    /// The per-service arrays: formation, energy, travel time, safe, flyable, per-drone energy.
    pub fn services(&self) -> ServiceArrays<'_> {
        ServiceArrays {
            formation: &self.formation,
            energy_j: &self.energy_j,
            travel_s: &self.time_s,
            safe: &self.safe,
            flyable: &self.flyable,
            drone_energy_j: &self.drone_j,
        }
    }

    #[inline]
    pub(super) fn e(&self, s: usize) -> &[f64] {
        &self.drone_j[s * self.n_drones..(s + 1) * self.n_drones]
    }

    /// The bounds' per-drone energies of service `s` (J): [`Composer::e`], or with rotation
    /// each drone's energy in its cheapest position.
    #[inline]
    pub(super) fn e_bound(&self, s: usize) -> &[f64] {
        match &self.rot {
            None => self.e(s),
            Some(r) => &r.bound_j[s * self.n_drones..(s + 1) * self.n_drones],
        }
    }

    #[inline]
    pub(super) fn is_station(&self, node: usize) -> bool {
        self.pads[node] > 0
    }

    /// Charge jobs (s) of a battery vector at a station.
    pub(super) fn jobs(&self, node: usize, battery: &[f64], out: &mut Vec<f64>) {
        out.clear();
        let p = self.power_w[node];
        out.extend(
            battery
                .iter()
                .zip(&self.full_j)
                .map(|(&b, &f)| if b < f { (f - b) / p } else { 0.0 }),
        );
    }

    pub(super) fn node_time(&self, node: usize, battery: &[f64], buf: &mut Vec<f64>) -> f64 {
        self.jobs(node, battery, buf);
        schedule_with_limit(buf, self.pads[node] as usize, self.makespan_limit).makespan_s
    }

    /// Reverse Dijkstra over flyable services: `dist[x] = min over sources z (init[z] + path
    /// weight x -> z)`, the weight of reverse edge `r` (see [`Reverse`]) being `w(r)`. `init` holds (node, start value).
    pub(super) fn reverse_multi(
        &self,
        init: &[(usize, f64)],
        w: impl Fn(usize) -> f64,
    ) -> Vec<f64> {
        let mut sc = Scratch::new(self.n_nodes);
        self.reverse_limited(&mut sc, init, f64::INFINITY, w, |_| true);
        sc.dist
    }

    pub(super) fn station_init(&self, value: &[f64]) -> Vec<(usize, f64)> {
        (0..self.n_nodes)
            .filter(|&x| self.is_station(x) && value[x].is_finite())
            .map(|x| (x, value[x]))
            .collect()
    }
}
