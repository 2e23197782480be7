//! The segment query with a memory of what blocked it: a planner's consecutive questions are
//! about neighbouring segments (a shortcut's candidates from one vertex, a corner's bisection,
//! an extension towards the same sample), and a segment blocked by an obstacle is usually
//! blocked again by the same one. [`World::is_segment_free_remembering`] asks the few
//! obstacles that blocked the latest segments first, each with the exact per-obstacle test of
//! [`World::is_segment_free`], and descends the BVH only when none of them blocks.
//!
//! **Same answers, always.** A remembered obstacle is asked only if its box meets the
//! capsule's box; its test then starts with the slab test on that box. A leaf's box in the
//! BVH contains the obstacle's box and every node's box its children's, so an obstacle that
//! blocks here is one the full descent reaches and would find blocking too: the memory only
//! changes how fast a blocked segment is found, never whether it is blocked (pinned by the
//! world tests on random and grazing segments, and by every plan and golden summary staying
//! the same). A memory used with another world only asks other obstacles of this world.

use glam::DVec3;
use parry3d_f64::bounding_volume::BoundingVolume;

use super::World;

/// How many recent blockers are remembered.
const REMEMBERED: usize = 4;

/// The obstacles that blocked the latest segment queries, most recent first.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct BlockerMemory {
    recent: [u32; REMEMBERED],
    len: usize,
}

impl BlockerMemory {
    /// Remembers `i` as the latest blocker (moved to the front if it was remembered).
    fn remember(&mut self, i: u32) {
        let at = self.recent[..self.len]
            .iter()
            .position(|&r| r == i)
            .unwrap_or_else(|| {
                self.len = (self.len + 1).min(REMEMBERED);
                self.len - 1
            });
        self.recent.copy_within(0..at, 1);
        self.recent[0] = i;
    }

    /// The remembered blockers, most recent first.
    pub fn recent(&self) -> &[u32] {
        &self.recent[..self.len]
    }
}

impl World {
    /// [`World::is_segment_free`], asking the obstacles in `memory` first and remembering the
    /// one that blocks (module doc: the answer is the same).
    pub fn is_segment_free_remembering(
        &self,
        a_ned: DVec3,
        b_ned: DVec3,
        clearance_m: f64,
        memory: &mut BlockerMemory,
    ) -> bool {
        let q = match self.segment_query(a_ned, b_ned, clearance_m) {
            Err(decided) => return decided,
            Ok(q) => q,
        };
        let n = self.aabbs.len();
        let remembered = memory.recent().iter().map(|&i| i as usize).find(|&i| {
            i < n
                && q.capsule_box.intersects(&self.aabbs[i])
                && !self.capsule_misses(i, &q.capsule, &q.slab)
        });
        let blocker = remembered
            .map(|i| i as u32)
            .or_else(|| self.first_blocker(&q));
        match blocker {
            Some(i) => {
                memory.remember(i);
                false
            }
            None => true,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_memory_keeps_the_latest_blockers_most_recent_first() {
        let mut m = BlockerMemory::default();
        for i in [3, 5, 7] {
            m.remember(i);
        }
        assert_eq!(m.recent(), &[7, 5, 3]);
        m.remember(3);
        assert_eq!(m.recent(), &[3, 7, 5]);
        for i in [9, 11] {
            m.remember(i);
        }
        assert_eq!(m.recent(), &[11, 9, 3, 7]);
        m.remember(7);
        assert_eq!(m.recent(), &[7, 11, 9, 3]);
    }
}
