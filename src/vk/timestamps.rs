//! Timestamp queries: the Vulkan counterpart of the thesis's CUDA events.

use std::sync::atomic::{AtomicU32, AtomicU64, Ordering};
use std::sync::Arc;

use ash::vk;

use super::context::{Context, Shared};
use super::error::check;
use super::error::{Error, Result};

/// A pool of timestamp queries filled in order during one recording, through
/// [`Recorder::timestamp`](super::Recorder::timestamp).
pub struct TimestampPool {
    pub(super) shared: Arc<Shared>,
    raw: vk::QueryPool,
    capacity: u32,
    used: AtomicU32,
    /// The recording (`Recorder`'s number) whose reset the queries' writes follow; 0 for
    /// none yet. A query written without a reset first is undefined in Vulkan.
    reset_in: AtomicU64,
    /// Keeps the low `timestampValidBits` bits: the rest are undefined.
    mask: u64,
    /// Nanoseconds per tick (`timestampPeriod`).
    period_ns: f64,
}

impl TimestampPool {
    /// `None` when the compute queue has no timestamps (`timestampValidBits` is 0).
    pub fn new(ctx: &Context, capacity: u32) -> Result<Option<Arc<Self>>> {
        let bits = ctx.info.timestamp_valid_bits;
        if bits == 0 {
            return Ok(None);
        }
        let info = vk::QueryPoolCreateInfo::default()
            .query_type(vk::QueryType::TIMESTAMP)
            .query_count(capacity.max(1));
        // SAFETY: valid create info on a live device.
        let raw = check(
            unsafe { ctx.device().create_query_pool(&info, None) },
            "creating the timestamp pool",
        )?;
        Ok(Some(Arc::new(TimestampPool {
            shared: ctx.shared.clone(),
            raw,
            capacity: capacity.max(1),
            used: AtomicU32::new(0),
            reset_in: AtomicU64::new(0),
            mask: if bits >= 64 {
                u64::MAX
            } else {
                (1u64 << bits) - 1
            },
            period_ns: f64::from(ctx.info.timestamp_period),
        })))
    }

    /// Records the reset of every query into `cmd`, the command buffer of recording number
    /// `recording`.
    pub(super) fn record_reset(&self, cmd: vk::CommandBuffer, recording: u64) {
        self.used.store(0, Ordering::Relaxed);
        self.reset_in.store(recording, Ordering::Relaxed);
        // SAFETY: `cmd` is recording, and the pool is not in use by pending work.
        unsafe {
            self.shared
                .device
                .cmd_reset_query_pool(cmd, self.raw, 0, self.capacity)
        };
    }

    /// Records a timestamp taken once all earlier commands reached `stage`; returns its
    /// index for [`TimestampPool::elapsed_ms`].
    pub(super) fn record_write(
        &self,
        cmd: vk::CommandBuffer,
        stage: vk::PipelineStageFlags,
        recording: u64,
    ) -> Result<u32> {
        if self.reset_in.load(Ordering::Relaxed) != recording {
            return Err(Error::Refused(
                "a timestamp in a pool not reset in this recording: reset_timestamps first".into(),
            ));
        }
        let index = self.used.load(Ordering::Relaxed);
        if index >= self.capacity {
            return Err(Error::Refused(format!(
                "more than {} timestamps in one frame",
                self.capacity
            )));
        }
        self.used.store(index + 1, Ordering::Relaxed);
        // SAFETY: `cmd` is recording; the query was reset in it.
        unsafe {
            self.shared
                .device
                .cmd_write_timestamp(cmd, stage, self.raw, index)
        };
        Ok(index)
    }

    /// (value, availability) of every query written so far, as the GPU has them now.
    /// Never waits.
    fn values_and_availability(&self, doing: &str) -> Result<Vec<[u64; 2]>> {
        let used = self.used.load(Ordering::Relaxed);
        let mut pairs = vec![[0u64; 2]; used as usize];
        if used == 0 {
            return Ok(pairs);
        }
        // SAFETY: the `used` queries were reset and recorded; without WAIT the call only
        // reports what is available.
        let result = unsafe {
            self.shared.device.get_query_pool_results(
                self.raw,
                0,
                &mut pairs,
                vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WITH_AVAILABILITY,
            )
        };
        match result {
            Ok(()) | Err(vk::Result::NOT_READY) => Ok(pairs),
            Err(e) => check(Err(e), doing),
        }
    }

    /// The raw values of the queries written, once the work that wrote them has completed;
    /// an error, never a wait, where any is not yet written (work still running, or never
    /// submitted).
    pub fn read(&self) -> Result<Vec<u64>> {
        let pairs = self.values_and_availability("reading timestamps")?;
        if let Some(missing) = pairs.iter().position(|p| p[1] == 0) {
            return Err(Error::Refused(format!(
                "timestamp {missing} of {} is not written yet: read timestamps after the \
                 submission that writes them has completed",
                pairs.len()
            )));
        }
        Ok(pairs.iter().map(|p| p[0]).collect())
    }

    /// How many of the queries written so far, counted from the first, the GPU has
    /// already written: a progress reading of work still running. Never waits.
    pub fn completed(&self) -> Result<u32> {
        let pairs = self.values_and_availability("reading timestamp availability")?;
        Ok(pairs.iter().take_while(|p| p[1] != 0).count() as u32)
    }

    /// Milliseconds from query `from` to query `to`: the difference taken modulo the
    /// valid bits (so a counter that wrapped still gives the right answer), times the period.
    pub fn elapsed_ms(&self, values: &[u64], from: u32, to: u32) -> f64 {
        let ticks = values[to as usize].wrapping_sub(values[from as usize]) & self.mask;
        ticks as f64 * self.period_ns / 1e6
    }
}

impl Drop for TimestampPool {
    fn drop(&mut self) {
        // SAFETY: the GPU is done with the pool when its owner drops it.
        unsafe { self.shared.device.destroy_query_pool(self.raw, None) };
    }
}
