//! A thread that owns DDS entities: they are created and used on one thread (no `Send`
//! requirements on them), the caller learns whether they could be created before `start`
//! returns, and the thread's loop ends when the worker is stopped or dropped. The simulated
//! robots and the robot-side watchdog run this way.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{mpsc, Arc};
use std::thread::JoinHandle;

/// A running DDS thread.
pub struct DdsThread {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

/// Why a DDS thread did not start: its own error, or the thread could not run.
#[derive(Debug)]
pub enum StartError<E> {
    /// `build` failed.
    Build(E),
    /// The thread could not be spawned, or ended before saying whether `build` worked.
    Thread(String),
}

impl DdsThread {
    /// Run `build` on a new thread named `name`, then `run` with what it built and the stop
    /// flag; returns once `build` has finished.
    pub fn start<B, E: Send + 'static>(
        name: &str,
        build: impl FnOnce() -> Result<B, E> + Send + 'static,
        run: impl FnOnce(B, &AtomicBool) + Send + 'static,
    ) -> Result<Self, StartError<E>> {
        let stop = Arc::new(AtomicBool::new(false));
        let (ready_tx, ready_rx) = mpsc::channel();
        let flag = stop.clone();
        let thread = std::thread::Builder::new()
            .name(name.into())
            .spawn(move || match build() {
                Ok(built) => {
                    let _ = ready_tx.send(Ok(()));
                    run(built, &flag);
                }
                Err(e) => {
                    let _ = ready_tx.send(Err(e));
                }
            })
            .map_err(|e| StartError::Thread(format!("cannot start the {name} thread: {e}")))?;
        match ready_rx.recv() {
            Ok(Ok(())) => Ok(Self { stop, thread: Some(thread) }),
            Ok(Err(e)) => Err(StartError::Build(e)),
            Err(_) => Err(StartError::Thread(format!("the {name} thread ended unexpectedly"))),
        }
    }

    /// Stop the loop and wait for the thread (its DDS entities close with it).
    pub fn halt(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for DdsThread {
    fn drop(&mut self) {
        self.halt();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn build_errors_come_back_and_the_loop_stops_on_halt() {
        let e = DdsThread::start("t", || Err::<(), _>("no"), |_, _| {});
        assert!(matches!(e, Err(StartError::Build("no"))));
        let (tx, rx) = mpsc::channel();
        let mut t = DdsThread::start(
            "t",
            || Ok::<_, ()>(7),
            move |n, stop| {
                while !stop.load(Ordering::Relaxed) {
                    std::thread::yield_now();
                }
                let _ = tx.send(n);
            },
        )
        .unwrap();
        t.halt();
        assert_eq!(rx.recv().unwrap(), 7);
    }
}
