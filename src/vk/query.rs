//! Timestamp queries for GPU timings.

use super::{Device, Result, VkContext};
use ash::vk;
use std::sync::Arc;

pub struct TimestampPool {
    device: Arc<Device>,
    pub(crate) raw: vk::QueryPool,
    pub(crate) count: u32,
}

impl TimestampPool {
    pub fn new(device: &Arc<Device>, count: u32) -> Result<TimestampPool> {
        let info = vk::QueryPoolCreateInfo::default().query_type(vk::QueryType::TIMESTAMP).query_count(count);
        // SAFETY: the device is alive.
        let raw = unsafe { device.raw.create_query_pool(&info, None) }.ctx("creating a timestamp query pool")?;
        Ok(TimestampPool { device: device.clone(), raw, count })
    }

    /// Reads every query (waiting for results) and returns ticks.
    pub fn read(&self) -> Result<Vec<u64>> {
        self.read_first(self.count)
    }

    /// Reads the first `n` queries (the ones a submission wrote; waiting on one never
    /// written would not return) and returns ticks.
    pub fn read_first(&self, n: u32) -> Result<Vec<u64>> {
        let mut data = vec![0u64; n.min(self.count) as usize];
        // SAFETY: the queries were written by a submission the caller waited for.
        unsafe {
            self.device
                .raw
                .get_query_pool_results(self.raw, 0, &mut data, vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WAIT)
        }
        .ctx("reading timestamps")?;
        Ok(data)
    }

    /// Milliseconds between queries `a` and `b`.
    pub fn elapsed_ms(&self, ticks: &[u64], a: usize, b: usize) -> f64 {
        ticks[b].saturating_sub(ticks[a]) as f64 * self.device.info.timestamp_period_ns * 1e-6
    }
}

impl Drop for TimestampPool {
    fn drop(&mut self) {
        // SAFETY: no pending submission writes these queries.
        unsafe { self.device.raw.destroy_query_pool(self.raw, None) };
    }
}
