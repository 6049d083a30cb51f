//! The bounded store of recent frames, at the recogniser's working size: while idle it holds the
//! pre-roll only, during a movement the whole movement, never more than its capacity. Frames that
//! leave it go to a pool and are reused, so that an hour of stream allocates what a minute does.

use std::collections::VecDeque;

use crate::frame::Frame;

/// Recent frames with their stream times, oldest first.
#[derive(Debug)]
pub struct FrameBuffer<F: Frame> {
    frames: VecDeque<F>,
    times: VecDeque<f64>,
    pool: Vec<F>,
    capacity: usize,
}

impl<F: Frame> FrameBuffer<F> {
    /// An empty buffer that never holds more than `capacity` frames (at least 1).
    pub fn new(capacity: usize) -> FrameBuffer<F> {
        FrameBuffer {
            frames: VecDeque::new(),
            times: VecDeque::new(),
            pool: Vec::new(),
            capacity: capacity.max(1),
        }
    }

    #[cfg(test)]
    /// Frames held.
    pub fn len(&self) -> usize {
        self.frames.len()
    }

    #[cfg(test)]
    /// True when no frame is held.
    pub fn is_empty(&self) -> bool {
        self.frames.is_empty()
    }

    /// True when the next push will drop the oldest frame.
    pub fn is_full(&self) -> bool {
        self.frames.len() >= self.capacity
    }

    #[cfg(test)]
    /// The most frames it holds.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Raises the capacity to `capacity` if it is below (a faster stream needs more frames for
    /// the same duration).
    pub fn reserve_to(&mut self, capacity: usize) {
        self.capacity = self.capacity.max(capacity);
    }

    /// A frame of `size` to fill: a pooled one when there is one.
    pub fn blank(&mut self, size: (usize, usize)) -> F {
        match self.pool.pop() {
            Some(f) if f.size() == size => f,
            _ => F::blank(size.0, size.1),
        }
    }

    /// Adds the frame taken at `t`, dropping the oldest when full.
    pub fn push(&mut self, t: f64, frame: F) {
        if self.is_full() {
            self.pop_front();
        }
        self.frames.push_back(frame);
        self.times.push_back(t);
    }

    /// The newest frame.
    pub fn last(&self) -> Option<&F> {
        self.frames.back()
    }

    /// The times of the frames taken in `[from, to]`, oldest first.
    pub fn times_between(&self, from: f64, to: f64) -> Vec<f64> {
        self.times.iter().copied().filter(|&t| t >= from && t <= to).collect()
    }

    /// Drops the frames taken before `t`.
    pub fn drop_before(&mut self, t: f64) {
        while self.times.front().is_some_and(|&f| f < t) {
            self.pop_front();
        }
    }

    /// Drops every frame.
    pub fn clear(&mut self) {
        while !self.frames.is_empty() {
            self.pop_front();
        }
    }

    /// Copies of the frames taken in `[from, to]`, with the first and last one's times.
    pub fn copy_between(&mut self, from: f64, to: f64) -> (Vec<F>, Option<(f64, f64)>) {
        let lo = self.times.partition_point(|&t| t < from);
        let hi = self.times.partition_point(|&t| t <= to);
        if lo >= hi {
            return (Vec::new(), None);
        }
        let frames = self.frames.range(lo..hi).cloned().collect();
        (frames, Some((self.times[lo], self.times[hi - 1])))
    }

    fn pop_front(&mut self) {
        self.times.pop_front();
        if let Some(f) = self.frames.pop_front() {
            // The pool never outgrows the buffer, so it is bounded too.
            if self.pool.len() < self.capacity {
                self.pool.push(f);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::GrayFrame;

    #[test]
    fn bounded_and_recycling() {
        let mut b: FrameBuffer<GrayFrame> = FrameBuffer::new(3);
        for i in 0..5 {
            let mut f = b.blank((2, 1));
            f.data.fill(i);
            b.push(i as f64, f);
        }
        assert_eq!(b.len(), 3);
        let (frames, span) = b.copy_between(2.5, 10.0);
        assert_eq!(frames.iter().map(|f| f.data[0]).collect::<Vec<_>>(), vec![3, 4]);
        assert_eq!(span, Some((3.0, 4.0)));
        assert_eq!(b.times_between(2.5, 10.0), vec![3.0, 4.0]);
        assert_eq!(b.last().map(|f| f.data[0]), Some(4));
        assert_eq!(b.copy_between(7.0, 9.0).1, None);
        b.drop_before(4.0);
        assert_eq!(b.len(), 1);
        // Two frames dropped into the pool here, one from the pushes (the other was reused).
        assert_eq!(b.pool.len(), 3);
        // A pooled frame of another size is not handed out.
        assert_eq!(b.blank((4, 4)).data.len(), 16);
        b.clear();
        assert!(b.is_empty() && b.pool.len() <= b.capacity());
    }
}
