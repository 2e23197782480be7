//! Declarations both binaries share with the C++ bridge (`ompl_bridge.cpp`): a leg as it
//! crosses, and what OMPL's callbacks check against, skyrelay's `World`, through two C
//! callbacks the bridge calls with a `Checker` as its context.

use std::cell::Cell;
use std::ffi::{c_int, c_void};

use glam::DVec3;
use skyrelay::world::World;

/// One leg for the bridge (mirrors `OmplLeg` in `ompl_bridge.cpp`), world NED [m].
#[repr(C)]
pub struct OmplLeg {
    pub lo: [f64; 3],
    pub hi: [f64; 3],
    pub start: [f64; 3],
    pub approach: [f64; 3],
    pub range_goal: f64,
    pub delta: f64,
}

/// The bridge's point and segment validity callbacks.
pub type PointFree = extern "C" fn(*const c_void, *const f64) -> c_int;
pub type SegmentFree = extern "C" fn(*const c_void, *const f64, *const f64) -> c_int;

/// The world and clearance the callbacks test, and how many segment tests they answered.
pub struct Checker<'a> {
    pub world: &'a World,
    pub clearance_m: f64,
    /// Segment tests answered so far (`segment_free` calls).
    pub calls: Cell<u64>,
}

impl<'a> Checker<'a> {
    pub fn new(world: &'a World, clearance_m: f64) -> Checker<'a> {
        Checker {
            world,
            clearance_m,
            calls: Cell::new(0),
        }
    }

    /// The context pointer to hand the bridge; valid while `self` is.
    pub fn as_ctx(&self) -> *const c_void {
        (self as *const Checker<'_>).cast()
    }
}

fn v3(p: *const f64) -> DVec3 {
    // SAFETY: the bridge passes pointers to three doubles.
    unsafe { DVec3::new(*p, *p.add(1), *p.add(2)) }
}

pub extern "C" fn point_free(ctx: *const c_void, p: *const f64) -> c_int {
    // SAFETY: ctx is the `Checker` passed to the bridge, alive for the call.
    let c = unsafe { &*(ctx as *const Checker<'_>) };
    c_int::from(c.world.is_point_free(v3(p), c.clearance_m))
}

pub extern "C" fn segment_free(ctx: *const c_void, a: *const f64, b: *const f64) -> c_int {
    // SAFETY: as in `point_free`.
    let c = unsafe { &*(ctx as *const Checker<'_>) };
    c.calls.set(c.calls.get() + 1);
    c_int::from(c.world.is_segment_free(v3(a), v3(b), c.clearance_m))
}

/// This thread's CPU time [ms] (`CLOCK_THREAD_CPUTIME_ID`, the clock the bridge reads too).
pub fn thread_cpu_ms() -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: a valid pointer to a timespec for the call.
    unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    ts.tv_sec as f64 * 1e3 + ts.tv_nsec as f64 * 1e-6
}
