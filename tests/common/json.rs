//! JSON helpers for the tests of runs that report timings (shared with the
//! lab's tests).

/// A run's JSON summary without its timings (`wall_s`) and command line
/// (`argv`), at every depth: what two replays of one run must agree on.
pub fn numbers(mut v: serde_json::Value) -> serde_json::Value {
    fn strip(v: &mut serde_json::Value) {
        if let Some(o) = v.as_object_mut() {
            o.remove("wall_s");
            o.remove("argv");
            o.values_mut().for_each(strip);
        }
    }
    strip(&mut v);
    v
}
