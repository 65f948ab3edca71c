//! A background thread that always works on the newest request: while it computes, newer requests replace
//! older waiting ones, so a fast slider never builds a queue and the UI shows the last finished result until
//! the next one is ready.

use std::sync::mpsc::{channel, Receiver, Sender, TryRecvError};
use std::thread::JoinHandle;

/// Something to call when a result is ready (the app's repaint request).
pub type Waker = std::sync::Arc<dyn Fn() + Send + Sync>;

/// A worker thread running `work` on the latest of the jobs sent to it.
pub struct LatestWorker<J: Send + 'static, R: Send + 'static> {
    jobs: Option<Sender<J>>,
    results: Receiver<R>,
    thread: Option<JoinHandle<()>>,
    pending: usize,
}

impl<J: Send + 'static, R: Send + 'static> LatestWorker<J, R> {
    /// Starts the thread. `work` runs once per job that is the newest when the thread gets to it; a panic
    /// inside it is caught and turned into a result by `on_panic`.
    pub fn spawn(
        name: &str,
        waker: Waker,
        work: impl Fn(J) -> R + Send + 'static,
        on_panic: impl Fn(String) -> R + Send + 'static,
    ) -> Self {
        let (job_tx, job_rx) = channel::<J>();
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
                    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| work(job)))
                        .unwrap_or_else(|payload| on_panic(panic_message(payload.as_ref())));
                    if result_tx.send(result).is_err() {
                        return;
                    }
                    waker();
                }
            })
            .ok();
        Self { jobs: Some(job_tx), results, thread, pending: 0 }
    }

    /// Queues a job (replacing any job still waiting).
    pub fn request(&mut self, job: J) {
        if let Some(tx) = &self.jobs {
            if tx.send(job).is_ok() {
                self.pending += 1;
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
}
