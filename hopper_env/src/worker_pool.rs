//! Persistent worker threads for the vector environment (docs/performance.md, Vector
//! environment). On the virtual machines this benchmark runs on, starting a thread and
//! joining it costs about 0.1 ms, and waking a parked one about as much, so the workers
//! stay alive from step to step. Nothing here waits for a thread that has not started
//! its job: the submitter takes back a job no worker has begun (`collect` runs it on the
//! calling thread), so a worker the scheduler has not run, because another process
//! holds its core, delays nobody. Waits block: a worker spins only briefly for its next
//! job before it parks, and `collect` spins briefly for a started job before it sleeps
//! on a condition variable, so a thread that waits gives its core to the one it waits
//! for. Hand-written because the project's dependencies have no thread pool (rayon is
//! not among them), and a job here is always one closure per worker per step.

use std::collections::VecDeque;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicU8, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How long a worker spins for its next job before it parks: longer than the Python
/// side of a vector step (tens of microseconds), short enough that a spinning worker
/// takes little from a caller that shares its core.
const SPIN: Duration = Duration::from_micros(SPIN_US);
const SPIN_US: u64 = 100;
/// How long `collect` spins for a started job before it sleeps: about one hop, the
/// most a worker still holds once the queues are empty.
const COLLECT_SPIN: Duration = Duration::from_micros(50);

const IDLE: u8 = 0;
const READY: u8 = 1;
const RUNNING: u8 = 2;
const DONE: u8 = 3;
const EXIT: u8 = 4;

type Job<T> = Box<dyn FnOnce() -> T + Send>;

struct Shared<T> {
    state: AtomicU8,
    job: Mutex<Option<Job<T>>>,
    /// The job's result, or None when the job panicked.
    result: Mutex<Option<Option<T>>>,
    park: Mutex<()>,
    /// Signalled when a job is submitted (or the worker is to exit).
    wake: Condvar,
    /// Signalled when a job is done.
    done: Condvar,
}

impl<T> Shared<T> {
    fn new() -> Self {
        Self {
            state: AtomicU8::new(IDLE),
            job: Mutex::new(None),
            result: Mutex::new(None),
            park: Mutex::new(()),
            wake: Condvar::new(),
            done: Condvar::new(),
        }
    }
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

fn run<T>(job: Option<Job<T>>) -> Option<T> {
    job.and_then(|job| catch_unwind(AssertUnwindSafe(job)).ok())
}

fn work_loop<T: Send + 'static>(shared: Arc<Shared<T>>) {
    loop {
        let start = Instant::now();
        loop {
            let state = shared.state.load(Ordering::Acquire);
            if state == EXIT {
                return;
            }
            // The submitter may take the job back at any moment before this succeeds.
            if state == READY
                && shared
                    .state
                    .compare_exchange(READY, RUNNING, Ordering::AcqRel, Ordering::Acquire)
                    .is_ok()
            {
                break;
            }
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
        }
        let job = shared.job.lock().unwrap_or_else(|e| e.into_inner()).take();
        let out = run(job);
        *shared.result.lock().unwrap_or_else(|e| e.into_inner()) = Some(out);
        let _guard = shared.park.lock().unwrap_or_else(|e| e.into_inner());
        shared.state.store(DONE, Ordering::Release);
        shared.done.notify_one();
    }
}

impl<T: Send + 'static> WorkerPool<T> {
    /// Grows the pool to `n` workers; false when a thread could not be started.
    pub fn ensure(&mut self, n: usize) -> bool {
        while self.workers.len() < n {
            let shared = Arc::new(Shared::new());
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

    /// Worker `i`'s job's result; None when it panicked. A job the worker has not
    /// started is taken back and run here, on the calling thread, so that the caller
    /// never waits for a worker the scheduler has not run.
    pub fn collect(&self, i: usize) -> Option<T> {
        let shared = &self.workers[i].shared;
        if shared
            .state
            .compare_exchange(READY, IDLE, Ordering::AcqRel, Ordering::Acquire)
            .is_ok()
        {
            let job = shared.job.lock().unwrap_or_else(|e| e.into_inner()).take();
            return run(job);
        }
        let start = Instant::now();
        while shared.state.load(Ordering::Acquire) != DONE && start.elapsed() < COLLECT_SPIN {
            std::hint::spin_loop();
        }
        if shared.state.load(Ordering::Acquire) != DONE {
            let guard = shared.park.lock().unwrap_or_else(|e| e.into_inner());
            // DONE is stored under this lock, so no notification is lost.
            let _guard = shared
                .done
                .wait_while(guard, |_| shared.state.load(Ordering::Acquire) != DONE)
                .unwrap_or_else(|e| e.into_inner());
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
    fn a_job_its_worker_never_starts_runs_on_the_caller() {
        // A worker the scheduler never runs: its state with no thread behind it.
        let pool: WorkerPool<std::thread::ThreadId> = WorkerPool {
            workers: vec![Worker {
                shared: Arc::new(Shared::new()),
                handle: None,
            }],
        };
        for _ in 0..2 {
            pool.submit(0, Box::new(|| std::thread::current().id()));
            assert_eq!(pool.collect(0), Some(std::thread::current().id()));
        }
    }

    #[test]
    fn collect_sleeps_until_a_started_job_is_done() {
        let mut pool: WorkerPool<(u32, std::thread::ThreadId)> = WorkerPool::default();
        assert!(pool.ensure(1));
        let (tx, rx) = std::sync::mpsc::channel::<u32>();
        pool.submit(
            0,
            Box::new(move || (rx.recv().unwrap_or(0), std::thread::current().id())),
        );
        while pool.workers[0].shared.state.load(Ordering::Acquire) != RUNNING {
            std::thread::sleep(Duration::from_millis(1));
        }
        let sender = std::thread::spawn(move || {
            // Far past COLLECT_SPIN, so collect has gone to sleep by then.
            std::thread::sleep(Duration::from_millis(20));
            tx.send(7).unwrap();
        });
        let (got, on) = pool.collect(0).unwrap();
        sender.join().unwrap();
        assert_eq!(got, 7);
        assert_ne!(on, std::thread::current().id());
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
