//! The network side's one tokio runtime. Every real link's sockets, timers, retries and
//! keep-alives run on it as tasks, and each link's tasks share one cancellation token,
//! fired when the link is dropped. H.264 decoding is CPU work, so it runs on the
//! runtime's blocking pool, fed by a channel, and never stalls a socket task.

use std::future::Future;
use std::sync::OnceLock;
use tokio::runtime::{Handle, Runtime};
use tokio_util::sync::CancellationToken;

static RUNTIME: OnceLock<Runtime> = OnceLock::new();

/// Worker threads: the links wait on sockets and timers; two keep a slow task from
/// delaying a hover.
const WORKERS: usize = 2;

/// The runtime, started on first use.
pub fn runtime() -> std::io::Result<&'static Runtime> {
    if let Some(rt) = RUNTIME.get() {
        return Ok(rt);
    }
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(WORKERS)
        .thread_name("skyframe-net")
        .enable_all()
        .build()?;
    Ok(RUNTIME.get_or_init(move || rt))
}

/// One link's tasks: spawned on the shared runtime, all cancelled together when this is
/// dropped (the link's sockets close as their tasks end).
#[derive(Debug)]
pub(crate) struct LinkTasks {
    handle: Handle,
    cancel: CancellationToken,
}

impl LinkTasks {
    /// A fresh set of tasks on the shared runtime.
    pub fn new() -> std::io::Result<LinkTasks> {
        Ok(LinkTasks {
            handle: runtime()?.handle().clone(),
            cancel: CancellationToken::new(),
        })
    }

    /// Runs `task` until it ends or the link is dropped.
    pub fn spawn(&self, task: impl Future<Output = ()> + Send + 'static) {
        let cancel = self.cancel.clone();
        self.handle.spawn(async move {
            tokio::select! {
                _ = cancel.cancelled() => {}
                _ = task => {}
            }
        });
    }

    /// Runs CPU-bound `work` on the blocking pool (it ends when its input channel closes).
    pub fn spawn_blocking(&self, work: impl FnOnce() + Send + 'static) {
        self.handle.spawn_blocking(work);
    }

    /// Runs `setup` to completion from outside the runtime (opening sockets, connecting).
    pub fn block_on<T>(&self, setup: impl Future<Output = T>) -> T {
        self.handle.block_on(setup)
    }
}

impl Drop for LinkTasks {
    fn drop(&mut self) {
        self.cancel.cancel();
    }
}

/// Makes a tokio socket of a bound std one (the runtime must be running, as it is).
pub(crate) fn udp(
    tasks: &LinkTasks,
    sock: std::net::UdpSocket,
) -> std::io::Result<tokio::net::UdpSocket> {
    sock.set_nonblocking(true)?;
    let _inside = tasks.handle.enter();
    tokio::net::UdpSocket::from_std(sock)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::Arc;
    use std::time::{Duration, Instant};

    #[test]
    fn dropping_the_tasks_ends_them_and_closes_their_sockets() {
        let tasks = LinkTasks::new().unwrap();
        let sock = udp(&tasks, std::net::UdpSocket::bind("127.0.0.1:0").unwrap()).unwrap();
        let at = sock.local_addr().unwrap();
        let ended = Arc::new(AtomicBool::new(false));
        struct Flag(Arc<AtomicBool>);
        impl Drop for Flag {
            fn drop(&mut self) {
                self.0.store(true, Ordering::SeqCst);
            }
        }
        let flag = Flag(ended.clone());
        tasks.spawn(async move {
            let _flag = flag;
            let mut buf = [0u8; 16];
            loop {
                let _ = sock.recv(&mut buf).await;
            }
        });
        std::thread::sleep(Duration::from_millis(50));
        assert!(!ended.load(Ordering::SeqCst), "the task runs until dropped");
        drop(tasks);
        let until = Instant::now() + Duration::from_secs(2);
        while !ended.load(Ordering::SeqCst) && Instant::now() < until {
            std::thread::sleep(Duration::from_millis(5));
        }
        assert!(ended.load(Ordering::SeqCst), "cancelled on drop");
        // The port is free again once the task is gone.
        let until = Instant::now() + Duration::from_secs(2);
        let rebound = loop {
            match std::net::UdpSocket::bind(at) {
                Ok(s) => break Some(s),
                Err(_) if Instant::now() < until => std::thread::sleep(Duration::from_millis(5)),
                Err(_) => break None,
            }
        };
        assert!(
            rebound.is_some(),
            "{at} still held after the link was dropped"
        );
    }
}
