//! A background thread that always works on the newest request: while it computes, newer requests replace
//! older waiting ones, so a fast slider never builds a queue and the UI shows the last finished result until
//! the next one is ready. A job that a newer request supersedes while it runs is told so through its
//! cancel flag; a worker started with [`LatestWorker::spawn_cancellable`] also drops its result, so a stale
//! region preview (two surface fills on a large region) does not hold up the one the user is waiting for,
//! while the highlight lines of a light being dragged keep arriving.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{channel, Receiver, Sender, TryRecvError};
use std::sync::Arc;
use std::thread::JoinHandle;

/// Something to call when a result is ready (the app's repaint request).
pub type Waker = std::sync::Arc<dyn Fn() + Send + Sync>;

/// A worker thread running `work` on the latest of the jobs sent to it.
pub struct LatestWorker<J: Send + 'static, R: Send + 'static> {
    jobs: Option<Sender<(J, Arc<AtomicBool>)>>,
    results: Receiver<R>,
    thread: Option<JoinHandle<()>>,
    pending: usize,
    /// The cancel flag of the newest job sent; the next request sets it.
    newest: Option<Arc<AtomicBool>>,
}

impl<J: Send + 'static, R: Send + 'static> LatestWorker<J, R> {
    /// Starts the thread. `work` runs once per job that is the newest when the thread gets to it, and every
    /// result is delivered (an older one is still better than nothing while a newer one computes); a
    /// panic inside it is caught and turned into a result by `on_panic`.
    pub fn spawn(
        name: &str,
        waker: Waker,
        work: impl Fn(J) -> R + Send + 'static,
        on_panic: impl Fn(String) -> R + Send + 'static,
    ) -> Self {
        Self::start(name, waker, move |job, _: &AtomicBool| work(job), on_panic, false)
    }

    /// Like [`LatestWorker::spawn`], but `work` also gets a flag that turns true when a newer job is
    /// requested, so that it may stop early, and the result of a job superseded that way is dropped.
    pub fn spawn_cancellable(
        name: &str,
        waker: Waker,
        work: impl Fn(J, &AtomicBool) -> R + Send + 'static,
        on_panic: impl Fn(String) -> R + Send + 'static,
    ) -> Self {
        Self::start(name, waker, work, on_panic, true)
    }

    fn start(
        name: &str,
        waker: Waker,
        work: impl Fn(J, &AtomicBool) -> R + Send + 'static,
        on_panic: impl Fn(String) -> R + Send + 'static,
        drop_superseded: bool,
    ) -> Self {
        let (job_tx, job_rx) = channel::<(J, Arc<AtomicBool>)>();
        let (result_tx, results) = channel::<R>();
        let thread = std::thread::Builder::new()
            .name(name.into())
            .spawn(move || {
                while let Ok(mut job) = job_rx.recv() {
                    loop {
                        match job_rx.try_recv() {
                            Ok(newer) => job = newer,
                            Err(TryRecvError::Empty) => break,
                            Err(TryRecvError::Disconnected) => return,
                        }
                    }
                    let (job, cancel) = job;
                    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| work(job, &cancel)))
                        .unwrap_or_else(|payload| on_panic(panic_message(payload.as_ref())));
                    // Each job has its own flag, set only by a newer request, whose job is then in the
                    // channel (or about to be): that one answers instead.
                    if drop_superseded && cancel.load(Ordering::SeqCst) {
                        continue;
                    }
                    if result_tx.send(result).is_err() {
                        return;
                    }
                    waker();
                }
            })
            .ok();
        Self { jobs: Some(job_tx), results, thread, pending: 0, newest: None }
    }

    /// Queues a job (replacing any job still waiting, and cancelling the one running).
    pub fn request(&mut self, job: J) {
        if let Some(tx) = &self.jobs {
            let cancel = Arc::new(AtomicBool::new(false));
            if tx.send((job, Arc::clone(&cancel))).is_ok() {
                self.pending += 1;
                if let Some(older) = self.newest.replace(cancel) {
                    older.store(true, Ordering::SeqCst);
                }
            }
        }
    }

    /// The newest finished result, if any arrived since the last call.
    pub fn latest(&mut self) -> Option<R> {
        let mut last = None;
        while let Ok(r) = self.results.try_recv() {
            last = Some(r);
        }
        if last.is_some() {
            self.pending = 0;
        }
        last
    }

    /// Whether jobs were sent whose result has not been collected yet.
    pub fn is_busy(&self) -> bool {
        self.pending > 0
    }

    /// Whether the thread could be started.
    pub fn is_running(&self) -> bool {
        self.thread.as_ref().is_some_and(|t| !t.is_finished())
    }
}

impl<J: Send + 'static, R: Send + 'static> Drop for LatestWorker<J, R> {
    fn drop(&mut self) {
        // Closing the channel ends the thread after its current job; do not wait for it.
        self.jobs = None;
    }
}

/// The text of a panic payload.
pub fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".into()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_panicking_job_becomes_a_result_and_the_worker_keeps_working() {
        let mut worker: LatestWorker<i32, Result<i32, String>> = LatestWorker::spawn(
            "test",
            std::sync::Arc::new(|| {}),
            |x| if x < 0 { panic!("negative input {x}") } else { Ok(x * 2) },
            Err,
        );
        let wait = |w: &mut LatestWorker<i32, Result<i32, String>>| loop {
            if let Some(r) = w.latest() {
                return r;
            }
            std::thread::sleep(std::time::Duration::from_millis(1));
        };
        worker.request(-1);
        let r = wait(&mut worker);
        assert!(matches!(&r, Err(m) if m.contains("negative input -1")), "{r:?}");
        worker.request(21);
        assert_eq!(wait(&mut worker), Ok(42));
        assert!(worker.is_running());
    }

    /// A job superseded while it runs sees its flag turn and its result never arrives; the newer job's
    /// does.
    #[test]
    fn a_superseded_job_is_cancelled_and_its_result_dropped() {
        let (started_tx, started_rx) = std::sync::mpsc::channel();
        let mut worker: LatestWorker<u32, (u32, bool)> = LatestWorker::spawn_cancellable(
            "test",
            std::sync::Arc::new(|| {}),
            move |x, cancel: &AtomicBool| {
                if x == 1 {
                    let _ = started_tx.send(());
                    let start = std::time::Instant::now();
                    while !cancel.load(Ordering::SeqCst) {
                        assert!(start.elapsed() < std::time::Duration::from_secs(30), "never cancelled");
                        std::thread::sleep(std::time::Duration::from_millis(1));
                    }
                    return (x, true);
                }
                (x, cancel.load(Ordering::SeqCst))
            },
            |_| (0, false),
        );
        worker.request(1);
        started_rx.recv().expect("the first job started");
        worker.request(2);
        let result = loop {
            if let Some(r) = worker.latest() {
                break r;
            }
            std::thread::sleep(std::time::Duration::from_millis(1));
        };
        assert_eq!(result, (2, false), "only the newer job answers, uncancelled");
        assert!(!worker.is_busy());
        std::thread::sleep(std::time::Duration::from_millis(20));
        assert!(worker.latest().is_none(), "the cancelled job's result was dropped");
    }

    /// Regression: with one shared flag, a request landing just after the worker took the job marked the
    /// newest job as superseded, its result was dropped, and nothing ever answered. However the requests
    /// and the worker interleave, the newest job answers.
    #[test]
    fn the_newest_job_always_answers() {
        let mut worker: LatestWorker<u32, u32> = LatestWorker::spawn_cancellable(
            "test",
            std::sync::Arc::new(|| {}),
            |x, _| {
                std::thread::sleep(std::time::Duration::from_micros(u64::from(x % 7) * 50));
                x
            },
            |_| 0,
        );
        for round in 0..50u32 {
            let last = round * 10 + 9;
            for x in round * 10..=last {
                worker.request(x);
                if x % 3 == 0 {
                    std::thread::sleep(std::time::Duration::from_micros(u64::from(x % 5) * 30));
                }
            }
            let start = std::time::Instant::now();
            let got = loop {
                if let Some(r) = worker.latest() {
                    if r == last {
                        break r;
                    }
                }
                assert!(start.elapsed() < std::time::Duration::from_secs(10), "round {round}: no answer");
                std::thread::sleep(std::time::Duration::from_micros(100));
            };
            assert_eq!(got, last);
        }
    }
}
