//! The recorder's buffers: series of scalars (dense, one row per frame, or sparse, with their
//! own times), rows at their own times, and trails (one piece per trail sample). Everything is sent
//! as columns ([`send_in_time_order`] or `send_columns`), never with Rerun's per-thread time.

use std::sync::Arc;

use rerun::external::arrow::array::Float64Array;
use rerun::external::nohash_hasher::IntMap;
use rerun::log::{Chunk, ChunkComponents, ChunkId, RowId};
use rerun::time::TimelineName;
use rerun::{
    AsComponents, Color, EntityPath, LineStrips3D, RecordingStream, RecordingStreamError, Scalars,
    SerializedComponentBatch, SerializedComponentColumn, SeriesLines, TimeColumn,
};

use super::error::RecorderError;
use super::options::{RecorderOptions, SIM_TIME, STEP};

/// One entity of `width` scalars per row. A dense series has a row every frame and shares the
/// batch's time columns; a sparse one ([`Series::sparse`]) keeps the times of its own rows
/// (a quantity that is not defined at every frame gets no row rather than a NaN placeholder).
#[derive(Debug)]
pub(super) struct Series {
    pub(super) path: String,
    pub(super) width: usize,
    pub(super) values: Vec<f64>,
    /// Own row times (sparse series only).
    own: Option<TimedRows<()>>,
}

impl Series {
    pub(super) fn new(path: String, width: usize) -> Self {
        Self {
            path,
            width,
            values: Vec::new(),
            own: None,
        }
    }

    pub(super) fn sparse(path: String, width: usize) -> Self {
        Self {
            own: Some(TimedRows::default()),
            ..Self::new(path, width)
        }
    }

    pub(super) fn push(&mut self, row: &[f64]) {
        debug_assert_eq!(row.len(), self.width);
        debug_assert!(self.own.is_none(), "a sparse series takes push_at");
        self.values.extend_from_slice(row);
    }

    /// A row of a sparse series at `(step, time_s)`.
    pub(super) fn push_at(&mut self, step: u64, time_s: f64, row: &[f64]) {
        debug_assert_eq!(row.len(), self.width);
        if let Some(own) = self.own.as_mut() {
            own.push(step, time_s, ());
            self.values.extend_from_slice(row);
        }
    }

    /// Logs the static `SeriesLines` style (names, colours, widths).
    pub(super) fn style(
        &self,
        rec: &RecordingStream,
        names: &[String],
        colors: &[Color],
        widths: &[f32],
    ) -> Result<(), RecorderError> {
        debug_assert_eq!(names.len(), self.width);
        send_static(
            rec,
            self.path.as_str(),
            &SeriesLines::new()
                .with_names(names.iter().map(String::as_str))
                .with_colors(colors.iter().copied())
                .with_widths(widths.iter().copied()),
        )?;
        Ok(())
    }

    pub(super) fn send(
        &mut self,
        rec: &RecordingStream,
        times: &[TimeColumn; 2],
        rows: usize,
    ) -> Result<(), RecorderError> {
        let own = self.own.as_mut().and_then(TimedRows::take);
        let (times, rows) = match (&self.own, &own) {
            (Some(_), Some((t, r))) => (t, r.len()),
            (Some(_), None) => return Ok(()),
            (None, _) => (times, rows),
        };
        if rows == 0 {
            return Ok(());
        }
        debug_assert_eq!(self.values.len(), rows * self.width);
        // The buffer becomes the Arrow array as it is (Scalars' own builder would copy each
        // value twice); a row is a list of `width` scalars.
        let values = Float64Array::from(std::mem::take(&mut self.values));
        let column = SerializedComponentBatch::new(Arc::new(values), Scalars::descriptor_scalars())
            .partitioned(std::iter::repeat_n(self.width, rows))?;
        send_in_time_order(rec, self.path.as_str(), times.clone(), [column])?;
        Ok(())
    }
}

/// Rows at their own times (events, labels, trail pieces), sent as one chunk per batch.
#[derive(Debug, Default)]
pub(super) struct TimedRows<T> {
    steps: Vec<i64>,
    times: Vec<f64>,
    values: Vec<T>,
}

impl<T> TimedRows<T> {
    pub(super) fn push(&mut self, step: u64, time_s: f64, value: T) {
        self.steps.push(step_i64(step));
        self.times.push(time_s);
        self.values.push(value);
    }

    pub(super) fn take(&mut self) -> Option<([TimeColumn; 2], Vec<T>)> {
        if self.values.is_empty() {
            return None;
        }
        let times = time_columns(&self.steps, &self.times);
        self.steps.clear();
        self.times.clear();
        Some((times, std::mem::take(&mut self.values)))
    }
}

pub(super) fn step_i64(step: u64) -> i64 {
    i64::try_from(step).unwrap_or(i64::MAX)
}

pub(super) fn time_columns(steps: &[i64], times_s: &[f64]) -> [TimeColumn; 2] {
    [
        TimeColumn::new_sequence(STEP, steps.iter().copied()),
        TimeColumn::new_duration_secs(SIM_TIME, times_s.iter().copied()),
    ]
}

/// Sends the columns of `path` as one chunk, its rows in the order given.
///
/// The frame buffers fill frame by frame, so their rows are in time order already;
/// `RecordingStream::send_columns` would sort them by their times all the same (a stable sort
/// with two map look-ups per comparison: about a fifth of the recorder's work on the mission's
/// thread) only to find them sorted. Rows that are not in time order on every timeline go the
/// `send_columns` way (sorted), so the result never depends on the caller.
pub(super) fn send_in_time_order(
    rec: &RecordingStream,
    path: impl Into<EntityPath>,
    times: impl IntoIterator<Item = TimeColumn>,
    columns: impl IntoIterator<Item = SerializedComponentColumn>,
) -> Result<(), RecorderError> {
    let id = ChunkId::new();
    let timelines: IntMap<TimelineName, TimeColumn> = times
        .into_iter()
        .map(|column| (*column.timeline().name(), column))
        .collect();
    let components: ChunkComponents = columns
        .into_iter()
        .map(|column| (column.descriptor, column.list_array))
        .collect();
    let chunk = if timelines.values().all(|t| t.times_raw().is_sorted()) {
        let rows = components
            .list_arrays()
            .next()
            .map_or(0, rerun::external::arrow::array::Array::len);
        // Row ids as Rerun makes them for a chunk: the ones after the chunk's id.
        let row_ids: Vec<RowId> =
            std::iter::successors(Some(RowId::from_tuid(id.next())), |r| Some(r.next()))
                .take(rows)
                .collect();
        Chunk::from_native_row_ids(id, path.into(), Some(true), &row_ids, timelines, components)
    } else {
        Chunk::from_auto_row_ids(id, path.into(), timelines, components)
    }
    .map_err(RecordingStreamError::from)?;
    rec.send_chunk(chunk);
    Ok(())
}

/// Sends one archetype as static data: a chunk without timelines, handed to the sink in call
/// order (a `log_static` row would wait in the batcher for a wall-clock tick, and two runs
/// would then write their chunks in different orders).
pub(super) fn send_static(
    rec: &RecordingStream,
    path: impl Into<rerun::EntityPath>,
    archetype: &dyn AsComponents,
) -> Result<(), RecorderError> {
    rec.send_columns(
        path,
        std::iter::empty::<TimeColumn>(),
        one_row_columns(archetype)?,
    )?;
    Ok(())
}

/// `archetype`'s components as columns of one row each.
fn one_row_columns(
    archetype: &dyn AsComponents,
) -> Result<Vec<rerun::SerializedComponentColumn>, RecorderError> {
    Ok(archetype
        .as_serialized_batches()
        .into_iter()
        .map(|batch| {
            let n = batch.array.len();
            batch.partitioned([n])
        })
        .collect::<Result<Vec<_>, _>>()?)
}

/// Sends one archetype as a single row at `(step, time_s)` without touching per-thread time.
pub(super) fn send_row(
    rec: &RecordingStream,
    path: &str,
    step: u64,
    time_s: f64,
    archetype: &dyn AsComponents,
) -> Result<(), RecorderError> {
    rec.send_columns(
        path,
        time_columns(&[step_i64(step)], &[time_s]),
        one_row_columns(archetype)?,
    )?;
    Ok(())
}

/// A flown trail as one entity: each row is the piece between two trail samples (a two-point
/// strip at the later sample's time). The 3D view shows the trail entities over the time range
/// from the start to the cursor (a per-entity `VisibleTimeRanges` override, see
/// [`blueprint`](super::blueprint)), so the trail grows with the time cursor, and the file holds
/// each point twice: O(length), with one entity per trail.
#[derive(Debug)]
pub(super) struct Trail {
    path: String,
    color: Color,
    /// Line width [ui points].
    width: f32,
    /// Index of the next sample on the grid of trail sample periods [-].
    next_slot: f64,
    /// The last sample, ENU [m].
    previous: Option<[f32; 3]>,
    pieces: TimedRows<[[f32; 3]; 2]>,
}

impl Trail {
    pub(super) fn new(path: String, color: Color, width: f32) -> Self {
        Self {
            path,
            color,
            width,
            next_slot: f64::NEG_INFINITY,
            previous: None,
            pieces: TimedRows::default(),
        }
    }

    /// Samples position `p` (ENU) [m] at `(step, time_s)` once per trail sample period.
    pub(super) fn sample(
        &mut self,
        step: u64,
        time_s: f64,
        p: [f32; 3],
        options: &RecorderOptions,
    ) {
        // On the period's grid: "a period after the last sample" would slip a frame whenever
        // rounding puts a frame just short of it.
        let slot = (time_s / options.trail_sample_period_s + 1e-6).floor();
        if slot < self.next_slot {
            return;
        }
        self.next_slot = slot + 1.0;
        if let Some(previous) = self.previous.replace(p) {
            self.pieces.push(step, time_s, [previous, p]);
        }
    }

    pub(super) fn send(&mut self, rec: &RecordingStream) -> Result<(), RecorderError> {
        if let Some((times, pieces)) = self.pieces.take() {
            let n = pieces.len();
            let columns = LineStrips3D::new(pieces)
                .with_colors(std::iter::repeat_n(self.color, n))
                .with_radii(std::iter::repeat_n(
                    rerun::Radius::new_ui_points(self.width),
                    n,
                ))
                .columns(std::iter::repeat_n(1, n))?;
            send_in_time_order(rec, self.path.as_str(), times, columns)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use rerun::external::re_log_types::LogMsg;
    use rerun::{RecordingStreamBuilder, Scalars};

    use super::*;

    /// The one chunk `send_in_time_order` sends for scalars `values` at sim times `times_s`,
    /// read back as (time [ns], value) rows in the chunk's order.
    fn sent(times_s: &[f64], values: &[f64]) -> Vec<(i64, f64)> {
        let (rec, storage) = RecordingStreamBuilder::new("buffers-test")
            .memory()
            .expect("memory stream");
        let steps: Vec<i64> = (0..times_s.len() as i64).collect();
        let column = Scalars::update_fields()
            .with_scalars(values.iter().copied())
            .columns_of_unit_batches()
            .expect("columns");
        send_in_time_order(&rec, "s", time_columns(&steps, times_s), column).expect("send");
        let chunks: Vec<Chunk> = storage
            .take()
            .iter()
            .filter_map(|m| match m {
                LogMsg::ArrowMsg(_, arrow) => Some(Chunk::from_arrow_msg(arrow).expect("chunk")),
                _ => None,
            })
            .filter(|c| c.entity_path() == &EntityPath::from("s"))
            .collect();
        assert_eq!(chunks.len(), 1);
        let chunk = &chunks[0];
        assert!(chunk.is_row_ids_sorted_uncached(), "row ids in order");
        let times = chunk.timelines()[&TimelineName::from(SIM_TIME)]
            .times_raw()
            .to_vec();
        let scalars = chunk
            .components()
            .get(Scalars::descriptor_scalars().component)
            .expect("scalars")
            .list_array
            .values()
            .as_any()
            .downcast_ref::<Float64Array>()
            .expect("f64")
            .values()
            .to_vec();
        times.into_iter().zip(scalars).collect()
    }

    #[test]
    fn rows_in_time_order_go_out_as_given_and_others_are_sorted() {
        assert_eq!(
            sent(&[0.0, 0.5, 1.0], &[3.0, 1.0, 2.0]),
            [(0, 3.0), (500_000_000, 1.0), (1_000_000_000, 2.0)]
        );
        // Out of order on sim time (the step column is in order): sorted as send_columns does.
        assert_eq!(
            sent(&[1.0, 0.0, 0.5], &[3.0, 1.0, 2.0]),
            [(0, 1.0), (500_000_000, 2.0), (1_000_000_000, 3.0)]
        );
    }
}
