//! Persistent worker threads for the vector environment (docs/performance.md, Vector
//! environment). On the virtual machines this benchmark runs on, starting a thread and
//! joining it costs about 0.1 ms, and waking a parked one about as much: at 64
//! sub-environments that is a quarter of a 2-thread step. A worker that stays alive and
//! spins for a short while after each job takes the next one at once; past that while
//! it parks, so an idle vector environment costs no CPU. Hand-written because the
//! project's dependencies have no thread pool (rayon is not among them), and a job here
//! is always one closure per worker per step.

use std::collections::VecDeque;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicU8, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How long a worker spins for its next job before it parks: longer than the Python
/// side of a vector step (tens of microseconds), far shorter than a step.
const SPIN: Duration = Duration::from_micros(500);

const IDLE: u8 = 0;
const READY: u8 = 1;
const DONE: u8 = 2;
const EXIT: u8 = 3;

type Job<T> = Box<dyn FnOnce() -> T + Send>;

struct Shared<T> {
    state: AtomicU8,
    job: Mutex<Option<Job<T>>>,
    /// The job's result, or None when the job panicked.
    result: Mutex<Option<Option<T>>>,
    park: Mutex<()>,
    wake: Condvar,
}

struct Worker<T> {
    shared: Arc<Shared<T>>,
    handle: Option<JoinHandle<()>>,
}

/// Worker threads, each running one job at a time and handing back its result.
pub struct WorkerPool<T: Send + 'static> {
    workers: Vec<Worker<T>>,
}

impl<T: Send + 'static> Default for WorkerPool<T> {
    fn default() -> Self {
        Self {
            workers: Vec::new(),
        }
    }
}

fn work_loop<T: Send + 'static>(shared: Arc<Shared<T>>) {
    loop {
        let start = Instant::now();
        let mut state = shared.state.load(Ordering::Acquire);
        while state != READY && state != EXIT {
            if start.elapsed() < SPIN {
                std::hint::spin_loop();
            } else {
                let guard = shared.park.lock().unwrap_or_else(|e| e.into_inner());
                // The state is read under the lock the submitter takes to set it, so
                // no wake-up is lost.
                let _guard = shared
                    .wake
                    .wait_while(guard, |_| {
                        let s = shared.state.load(Ordering::Acquire);
                        s != READY && s != EXIT
                    })
                    .unwrap_or_else(|e| e.into_inner());
            }
            state = shared.state.load(Ordering::Acquire);
        }
        if state == EXIT {
            return;
        }
        let job = shared.job.lock().unwrap_or_else(|e| e.into_inner()).take();
        let out = job.and_then(|job| catch_unwind(AssertUnwindSafe(job)).ok());
        *shared.result.lock().unwrap_or_else(|e| e.into_inner()) = Some(out);
        shared.state.store(DONE, Ordering::Release);
    }
}

impl<T: Send + 'static> WorkerPool<T> {
    /// Grows the pool to `n` workers; false when a thread could not be started.
    pub fn ensure(&mut self, n: usize) -> bool {
        while self.workers.len() < n {
            let shared = Arc::new(Shared {
                state: AtomicU8::new(IDLE),
                job: Mutex::new(None),
                result: Mutex::new(None),
                park: Mutex::new(()),
                wake: Condvar::new(),
            });
            let theirs = Arc::clone(&shared);
            match std::thread::Builder::new()
                .name("hopper-vec-env".into())
                .spawn(move || work_loop(theirs))
            {
                Ok(handle) => self.workers.push(Worker {
                    shared,
                    handle: Some(handle),
                }),
                Err(_) => return false,
            }
        }
        true
    }

    /// Starts `job` on worker `i` (which must be idle: every `submit` is followed by
    /// its `collect`).
    pub fn submit(&self, i: usize, job: Job<T>) {
        let shared = &self.workers[i].shared;
        *shared.job.lock().unwrap_or_else(|e| e.into_inner()) = Some(job);
        let _guard = shared.park.lock().unwrap_or_else(|e| e.into_inner());
        shared.state.store(READY, Ordering::Release);
        shared.wake.notify_one();
    }

    /// Waits for worker `i`'s job; None when it panicked.
    pub fn collect(&self, i: usize) -> Option<T> {
        let shared = &self.workers[i].shared;
        let start = Instant::now();
        while shared.state.load(Ordering::Acquire) != DONE {
            if start.elapsed() < SPIN {
                std::hint::spin_loop();
            } else {
                std::thread::yield_now();
            }
        }
        let out = shared
            .result
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .take()
            .flatten();
        shared.state.store(IDLE, Ordering::Release);
        out
    }
}

impl<T: Send + 'static> Drop for WorkerPool<T> {
    fn drop(&mut self) {
        for w in &self.workers {
            let _guard = w.shared.park.lock().unwrap_or_else(|e| e.into_inner());
            w.shared.state.store(EXIT, Ordering::Release);
            w.shared.wake.notify_one();
        }
        for w in &mut self.workers {
            if let Some(h) = w.handle.take() {
                let _ = h.join();
            }
        }
    }
}

/// One queue of work items per thread. A thread takes from the front of its own queue
/// and, once that is empty, from the back of the fullest other one: each thread mostly
/// does its own items, and none waits while another still has items queued.
pub struct StealQueues<T> {
    queues: Vec<Mutex<VecDeque<T>>>,
}

impl<T> StealQueues<T> {
    /// `threads` empty queues with room for `capacity` items each.
    pub fn new(threads: usize, capacity: usize) -> Self {
        Self {
            queues: (0..threads.max(1))
                .map(|_| Mutex::new(VecDeque::with_capacity(capacity)))
                .collect(),
        }
    }

    fn queue(&self, k: usize) -> std::sync::MutexGuard<'_, VecDeque<T>> {
        self.queues[k % self.queues.len()]
            .lock()
            .unwrap_or_else(|e| e.into_inner())
    }

    /// Queues `item` for thread `k`.
    pub fn push(&self, k: usize, item: T) {
        self.queue(k).push_back(item);
    }

    /// The next item for thread `k`: its own first, else the last of the fullest other
    /// queue; None when every queue is empty.
    pub fn take(&self, k: usize) -> Option<T> {
        if let Some(item) = self.queue(k).pop_front() {
            return Some(item);
        }
        loop {
            let (fullest, len) = (0..self.queues.len())
                .filter(|&j| j != k % self.queues.len())
                .map(|j| (j, self.queue(j).len()))
                .max_by_key(|&(_, len)| len)?;
            if len == 0 {
                return None;
            }
            // Another thread may have emptied it since; then look again.
            if let Some(item) = self.queue(fullest).pop_back() {
                return Some(item);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jobs_come_back_in_order_after_the_workers_park() {
        let mut pool: WorkerPool<Vec<u64>> = WorkerPool::default();
        assert!(pool.ensure(2));
        for round in 0..3u64 {
            for i in 0..2 {
                let data: Vec<u64> = (0..4).map(|k| k + 10 * i as u64 + 100 * round).collect();
                pool.submit(
                    i,
                    Box::new(move || data.into_iter().map(|x| x * 2).collect()),
                );
            }
            for i in 0..2 {
                let want: Vec<u64> = (0..4)
                    .map(|k| 2 * (k + 10 * i as u64 + 100 * round))
                    .collect();
                assert_eq!(pool.collect(i), Some(want));
            }
            // Past the spin, the workers park; the next round must still wake them.
            std::thread::sleep(SPIN * 4);
        }
    }

    #[test]
    fn each_thread_takes_its_own_items_first_then_the_others_last_ones() {
        let q: StealQueues<u32> = StealQueues::new(2, 4);
        for i in 0..4 {
            q.push(0, i);
        }
        q.push(1, 10);
        assert_eq!(q.take(1), Some(10));
        assert_eq!(q.take(1), Some(3));
        assert_eq!(q.take(0), Some(0));
        assert_eq!(q.take(1), Some(2));
        assert_eq!(q.take(0), Some(1));
        assert_eq!(q.take(0), None);
        assert_eq!(q.take(1), None);
    }

    #[test]
    fn a_panicking_job_is_reported_and_the_worker_lives_on() {
        let mut pool: WorkerPool<u32> = WorkerPool::default();
        assert!(pool.ensure(1));
        pool.submit(0, Box::new(|| panic!("job failed")));
        assert_eq!(pool.collect(0), None);
        pool.submit(0, Box::new(|| 7));
        assert_eq!(pool.collect(0), Some(7));
    }
}
