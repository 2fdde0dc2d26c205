//! Pendant trees: the parts of the network no optimal walk enters, except to leave its source or
//! reach its target.
//!
//! Strip, again and again, every node that is not a station and whose services (in and out,
//! loops aside) all join it to one other node. What is stripped is a forest of trees, each
//! hanging by one road from the rest, with no station inside. A walk that enters such a tree
//! from outside must leave it by the same road: a closed excursion with no charge on it. Energies
//! and times are >= 0, so cutting the excursion leaves every later battery at least as high and
//! the time and energy no larger (with rotation in flight, no more reassignments either: the
//! assignments before and after the excursion differ at most once where they differed at least
//! once). So some optimal walk from `s` to `t` visits a stripped node only on the way from `s`
//! up to the rest of the network, or down from it to `t`: the nodes on their chains of parents.
//! The search ([`Composer::search_loop`]) enters no other stripped node.
//!
//! The search also flies no U-turn right after a flight (flying straight back, with no charge
//! between, is such an excursion too), and so a label at a *chain node* (two neighbours, no
//! station) has one move: [`chain_next`] gives it, and the search flies a whole chain in one
//! step. Dominance stays sound without the U-turn: when a label that may not turn back dominates
//! one that may, its parent dominates the state after the turn, and so on back along its
//! ancestry to a label that may take the move (the start and a charge may take any).
//!
//! On Porto's drive network (62,764 nodes, 10 % stations) 17.6 % of the nodes are stripped and
//! 19.8 % more are chain nodes (`docs/compose.md`, "Pendant trees, U-turns and chains").

use super::labels::{CHARGE, NONE};
use super::network::Composer;

/// Per node, the node it hangs from when it is stripped (the one other end of its services at
/// the time), or [`NONE`] for the nodes that stay. `station[x]`: `x` is a station (never
/// stripped).
pub(super) fn pendant_parents(n_nodes: usize, u: &[u32], v: &[u32], station: &[bool]) -> Vec<u32> {
    // undirected neighbour lists (both directions of a road are one neighbour; loops left out)
    let mut deg = vec![0u32; n_nodes + 1];
    for (&a, &b) in u.iter().zip(v) {
        if a != b {
            deg[a as usize] += 1;
            deg[b as usize] += 1;
        }
    }
    let mut start = vec![0usize; n_nodes + 1];
    for x in 0..n_nodes {
        start[x + 1] = start[x] + deg[x] as usize;
    }
    let mut fill = start.clone();
    let mut nbr = vec![0u32; start[n_nodes]];
    for (&a, &b) in u.iter().zip(v) {
        if a != b {
            nbr[fill[a as usize]] = b;
            fill[a as usize] += 1;
            nbr[fill[b as usize]] = a;
            fill[b as usize] += 1;
        }
    }
    // distinct live neighbours per node
    let mut live = vec![0u32; n_nodes];
    for x in 0..n_nodes {
        let s = &mut nbr[start[x]..start[x + 1]];
        s.sort_unstable();
        live[x] = s
            .iter()
            .enumerate()
            .filter(|&(k, y)| k == 0 || s[k - 1] != *y)
            .count() as u32;
    }
    let mut parent = vec![NONE; n_nodes];
    let mut gone = vec![false; n_nodes];
    let mut stack: Vec<u32> = (0..n_nodes as u32)
        .filter(|&x| live[x as usize] <= 1 && !station[x as usize])
        .collect();
    while let Some(x) = stack.pop() {
        let x = x as usize;
        if gone[x] || live[x] > 1 || station[x] {
            continue;
        }
        // its one live neighbour (none: an isolated node, or the last of a station-free tree)
        let s = &nbr[start[x]..start[x + 1]];
        let Some(&y) = s.iter().find(|&&y| !gone[y as usize]) else {
            // a component with no station that is a tree: it keeps its last node, so that a
            // walk inside it stays possible (its nodes hang from this one)
            continue;
        };
        gone[x] = true;
        parent[x] = y;
        let y = y as usize;
        live[y] -= 1;
        if live[y] <= 1 && !station[y] {
            stack.push(y as u32);
        }
    }
    parent
}

impl Composer {
    /// `y` is a stripped node off the chains `keep` ([`Reach::keep`]): no optimal
    /// walk of the search enters it.
    #[inline]
    pub(super) fn pruned(&self, y: usize, keep: &[u32]) -> bool {
        !self.pendant.is_empty() && self.pendant[y] != NONE && !keep.contains(&(y as u32))
    }

    /// How many nodes are stripped (0 when pruning is off).
    pub fn pendant_nodes(&self) -> usize {
        self.pendant.iter().filter(|&&p| p != NONE).count()
    }
}

/// Per service `a -> x`, the service the swarm must fly next when `x` is a *chain node*, or
/// [`NONE`]. A chain node is not a station, not stripped, and joined to exactly two other
/// nodes that stay, `a` and `b`, with exactly one service `x -> b`. The search flies no U-turn
/// after a flight ([`Composer::search_loop`]) and enters no stripped node off its chains, so a
/// label arriving at `x` from `a` has that one service as its only move (unless `x` ends the
/// request or a pendant chain of it: [`Reach::stops`]). It then flies the whole chain in one
/// step, without storing a label at each chain node.
pub(super) fn chain_next(
    n_nodes: usize,
    u: &[u32],
    v: &[u32],
    station: &[bool],
    parent: &[u32],
) -> Vec<u32> {
    let core = |x: u32| parent[x as usize] == NONE;
    // per node, its two other core neighbours (NONE: fewer so far), and a third marks more
    let mut two = vec![[NONE; 2]; n_nodes];
    let mut more = vec![false; n_nodes];
    let mut add = |x: u32, y: u32| {
        let t = &mut two[x as usize];
        if t[0] == y || t[1] == y {
        } else if t[0] == NONE {
            t[0] = y;
        } else if t[1] == NONE {
            t[1] = y;
        } else {
            more[x as usize] = true;
        }
    };
    for (&a, &b) in u.iter().zip(v) {
        if a != b && core(a) && core(b) {
            add(a, b);
            add(b, a);
        }
    }
    let chain = |x: usize| !station[x] && parent[x] == NONE && !more[x] && two[x][1] != NONE;
    // per chain node, its one out-service to each of the two (NONE: none, CHARGE: several)
    let mut out = vec![[NONE; 2]; n_nodes];
    for (s, (&x, &y)) in u.iter().zip(v).enumerate() {
        let x = x as usize;
        if chain(x) && x != y as usize {
            let k = (two[x][1] == y) as usize;
            if two[x][k] != y {
                continue;
            }
            out[x][k] = if out[x][k] == NONE { s as u32 } else { CHARGE };
        }
    }
    u.iter()
        .zip(v)
        .map(|(&a, &x)| {
            let x = x as usize;
            if a as usize == x || !chain(x) || !two[x].contains(&a) {
                return NONE;
            }
            // arriving from two[x][k], the one move is to the other
            let k = (two[x][0] == a) as usize;
            match out[x][k] {
                CHARGE => NONE,
                s => s,
            }
        })
        .collect()
}

/// What one request may do in the pendant trees and where its chains stop
/// ([`Composer::reach`]).
pub(super) struct Reach {
    /// The stripped nodes it may enter: the chains of parents of its source and target.
    pub(super) keep: Vec<u32>,
    /// The nodes where a flight through a chain stops even when it could go on: the source, the
    /// target and the nodes their pendant chains hang from.
    pub(super) stops: [u32; 4],
}

impl Composer {
    /// The [`Reach`] of a request from `source` to `target` (internal numbering).
    pub(super) fn reach(&self, source: usize, target: usize) -> Reach {
        let mut keep = Vec::new();
        let mut stops = [source as u32, target as u32, NONE, NONE];
        if !self.pendant.is_empty() {
            for (k, mut x) in [source, target].into_iter().enumerate() {
                while self.pendant[x] != NONE {
                    keep.push(x as u32);
                    x = self.pendant[x] as usize;
                }
                stops[2 + k] = x as u32;
            }
        }
        Reach { keep, stops }
    }

    /// The last service of a flight that started with service `first` and ended at `node`
    /// (the same service unless it flew a chain: [`chain_next`]).
    #[inline]
    pub(super) fn last_service(&self, first: u32, node: usize) -> u32 {
        let mut s = first;
        while self.v[s as usize] as usize != node {
            s = self.chain[s as usize];
        }
        s
    }
}
