//! A hop allocates nothing on the heap, with every method and on both plants
//! (docs/performance.md, Targets; docs/model3d.md, At a glance): the state, the stages
//! and the event bookkeeping are fixed-size values on the stack. Counted with a
//! global allocator that counts the allocations of the calling thread; the one place in
//! the project with `unsafe`, because `GlobalAlloc` is an unsafe trait. This file holds a
//! single test, so no other test of the binary allocates while it counts.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use hopper_env::env::ActionMode;
use hopper_env::plant3d::{HopRecord3d, Sim3dConfig, Simulator3d};
use hopper_env::sim::NOMINAL_STANCE_TIME;
use hopper_env::{HopperEnv, Method, Scenario};
use nalgebra::Vector3;

struct Counting;

thread_local! {
    // const-initialised: reading it never allocates, so it is safe inside `alloc`.
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

// SAFETY: every call is forwarded unchanged to the system allocator; the counter is a
// thread-local Cell that needs no allocation.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        // SAFETY: the caller's contract for `alloc` is passed on as it is.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from `System.alloc` with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        // SAFETY: as for `alloc` and `dealloc`.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> u64 {
    ALLOCATIONS.with(Cell::get)
}

fn env(name: &str, method: &str) -> HopperEnv {
    let mut sc = Scenario::builtin(name).unwrap();
    sc.overrides =
        serde_json::from_value(serde_json::json!({"integrator": {"method": method}})).unwrap();
    sc.validate().unwrap();
    let mut env = HopperEnv::new(sc, ActionMode::Metres).unwrap();
    env.reset(Some(0));
    env
}

#[test]
fn a_hop_allocates_nothing() {
    for name in ["vertical", "lateral_050", "lateral_045"] {
        for method in ["dop853", "dopri5", "rodas5p"] {
            let mut e = env(name, method);
            let mut hops = 0;
            let before = allocations();
            // Both clip-free and bound settings (the leg then grazes its stop).
            for k in 0..100 {
                let setting = if k % 2 == 0 { 0.27 } else { 0.285 };
                let r = e.step(setting).unwrap();
                assert!(!r.terminated, "{name} {method}: {:?}", r.info.failure);
                hops += 1;
                if r.truncated {
                    break;
                }
            }
            let n = allocations() - before;
            assert_eq!(n, 0, "{name} {method}: {n} allocations in {hops} hops");
        }
    }
    // The 3-D plant (docs/model3d.md): along a heading, off the axes, with each method.
    for method in [Method::Dop853, Method::Dopri5, Method::Rodas5p] {
        let mut cfg = Sim3dConfig::default();
        cfg.integrator.method = method;
        let heading = 30f64.to_radians();
        let mut sim = Simulator3d::new(cfg, 0.55, Vector3::zeros(), heading, NOMINAL_STANCE_TIME);
        let mut rec = HopRecord3d::default();
        let before = allocations();
        for k in 0..60 {
            sim.st.inputs.v_d = (k as f64 / 40.0).min(1.0);
            let setting = if k % 2 == 0 { 0.27 } else { 0.285 };
            assert!(
                sim.hop(setting, &mut rec, &mut ()).is_ok(),
                "3-D {method:?} hop {k}"
            );
        }
        let n = allocations() - before;
        assert_eq!(n, 0, "3-D {method:?}: {n} allocations in 60 hops");
    }
    // The counter counts: building an environment allocates.
    let before = allocations();
    let _ = env("vertical", "dop853");
    assert!(allocations() > before);
}
