//! Background jobs on named threads. Each job sends progress and one final
//! reply over a channel the app polls every frame; every message wakes the
//! UI. A job that panics or cannot be started still sends its final reply
//! (built by its `failed` function), so nothing waits for it forever.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::mpsc::{channel, Receiver, Sender};
use std::sync::Arc;

/// Wakes the UI (egui's `request_repaint`; a no-op in headless use).
pub type Waker = Arc<dyn Fn() + Send + Sync>;

enum Message<R> {
    Progress(R),
    Done(R),
}

/// What a running job uses to report progress.
pub struct Progress<'a, R> {
    tx: &'a Sender<Message<R>>,
    waker: &'a Waker,
}

impl<R> Progress<'_, R> {
    pub fn send(&self, reply: R) {
        // The app may be gone (closing); nothing is left to tell then.
        if self.tx.send(Message::Progress(reply)).is_ok() {
            (self.waker)();
        }
    }
}

/// Runs jobs whose replies are of type `R`.
pub struct Worker<R> {
    tx: Sender<Message<R>>,
    rx: Receiver<Message<R>>,
    running: usize,
    waker: Waker,
}

impl<R: Send + 'static> Worker<R> {
    pub fn new(waker: Waker) -> Self {
        let (tx, rx) = channel();
        Worker {
            tx,
            rx,
            running: 0,
            waker,
        }
    }

    /// Runs `job` on a thread named after `what`. If the job panics, or no
    /// thread can be started, `failed` builds its final reply from a
    /// one-line reason.
    pub fn run<J, F>(&mut self, what: &str, job: J, failed: F)
    where
        J: FnOnce(&Progress<R>) -> R + Send + 'static,
        F: Fn(String) -> R + Send + Sync + 'static,
    {
        let failed = Arc::new(failed);
        let on_spawn_error = failed.clone();
        let (tx, waker) = (self.tx.clone(), self.waker.clone());
        let label = what.to_string();
        let spawned = std::thread::Builder::new()
            .name(format!("calib: {what}"))
            .spawn(move || {
                let progress = Progress {
                    tx: &tx,
                    waker: &waker,
                };
                let reply = match catch_unwind(AssertUnwindSafe(|| job(&progress))) {
                    Ok(reply) => reply,
                    Err(panic) => failed(format!(
                        "{label} failed unexpectedly ({}); the app is still usable, please report this",
                        panic_text(panic.as_ref())
                    )),
                };
                if tx.send(Message::Done(reply)).is_ok() {
                    waker();
                }
            });
        self.running += 1;
        if let Err(e) = spawned {
            let reply = on_spawn_error(format!("cannot start a thread for {what}: {e}"));
            // Our own receiver is alive while `self` is.
            let _ = self.tx.send(Message::Done(reply));
            (self.waker)();
        }
    }

    /// Every reply that has arrived, in order.
    pub fn poll(&mut self) -> Vec<R> {
        let mut replies = Vec::new();
        for message in self.rx.try_iter() {
            match message {
                Message::Progress(r) => replies.push(r),
                Message::Done(r) => {
                    self.running = self.running.saturating_sub(1);
                    replies.push(r);
                }
            }
        }
        replies
    }

    /// Jobs whose final reply has not been polled yet.
    pub fn busy(&self) -> usize {
        self.running
    }
}

fn panic_text(panic: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = panic.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = panic.downcast_ref::<String>() {
        s.clone()
    } else {
        "panic".to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wait<R: Send + 'static>(w: &mut Worker<R>) -> Vec<R> {
        let mut all = Vec::new();
        for _ in 0..500 {
            all.extend(w.poll());
            if w.busy() == 0 {
                return all;
            }
            std::thread::sleep(std::time::Duration::from_millis(2));
        }
        panic!("job did not finish");
    }

    #[test]
    fn a_panicking_job_still_answers() {
        let mut w: Worker<Result<u32, String>> = Worker::new(Arc::new(|| {}));
        w.run(
            "a test job",
            |p| {
                p.send(Ok(1));
                panic!("boom")
            },
            Err,
        );
        w.run("a good job", |_| Ok(2), Err);
        let replies = wait(&mut w);
        assert_eq!(w.busy(), 0);
        assert!(
            replies.contains(&Ok(1)) && replies.contains(&Ok(2)),
            "{replies:?}"
        );
        let err = replies
            .iter()
            .find_map(|r| r.clone().err())
            .expect("failure reply");
        assert!(
            err.contains("a test job failed unexpectedly (boom)"),
            "{err}"
        );
    }
}
