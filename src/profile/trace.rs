//! The Chrome trace-event format (opens in Perfetto and chrome://tracing): one complete
//! ("X") event per kernel launch on a GPU track, and the frame on a track of its own.

use serde_json::{json, Value};

use crate::gpu::FrameProfile;

/// Trace JSON of one frame; times in microseconds from the start of the frame.
pub fn chrome_trace(frame: &FrameProfile) -> String {
    let us = |ms: f64| ms * 1e3;
    let mut events: Vec<Value> = vec![
        json!({"name": "process_name", "ph": "M", "pid": 1,
               "args": {"name": format!("GPU: {}", frame.device)}}),
        json!({"name": "thread_name", "ph": "M", "pid": 1, "tid": 0, "args": {"name": "frame"}}),
        json!({"name": "thread_name", "ph": "M", "pid": 1, "tid": 1, "args": {"name": "kernels"}}),
    ];
    if let Some(total) = frame.frame_ms {
        events.push(
            json!({"name": "frame", "cat": "frame", "ph": "X", "pid": 1, "tid": 0,
                           "ts": 0.0, "dur": us(total),
                           "args": {"tiles": frame.plan.tiles, "schedule": frame.schedule}}),
        );
    }
    for d in &frame.dispatches {
        events.push(json!({
            "name": format!("{} (depth {})", d.kernel, d.level),
            "cat": "kernel", "ph": "X", "pid": 1, "tid": 1,
            "ts": us(d.start_ms), "dur": us(d.ms),
            "args": {"kernel": d.kernel, "level": d.level, "tile": d.tile},
        }));
    }
    let trace = json!({"traceEvents": events, "displayTimeUnit": "ms",
                       "otherData": {"device": frame.device, "driver": frame.driver}});
    serde_json::to_string(&trace).expect("a trace always serialises")
}
