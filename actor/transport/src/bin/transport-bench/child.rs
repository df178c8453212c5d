//! The receiving side runs as a child process of the benchmark itself (a hidden
//! subcommand). It talks over stdout lines; every wait on it has a timeout, and the child is
//! killed if the parent gives up or fails.

use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc::{Receiver, RecvTimeoutError, channel};
use std::time::Duration;

use anyhow::{Context, Result, anyhow, bail};

/// A running child; killed on drop unless it has exited.
#[derive(Debug)]
pub(crate) struct ChildProc {
    child: Child,
    lines: Receiver<String>,
    timeout: Duration,
    what: String,
}

impl ChildProc {
    /// Starts this executable with `args`.
    pub(crate) fn spawn(args: &[String], timeout: Duration) -> Result<ChildProc> {
        let exe = std::env::current_exe().context("locating the benchmark executable")?;
        let mut child = Command::new(exe)
            .args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .context("starting the receiving child")?;
        let stdout = child
            .stdout
            .take()
            .ok_or_else(|| anyhow!("child has no stdout"))?;
        let (tx, lines) = channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines() {
                let Ok(line) = line else { break };
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        Ok(ChildProc {
            child,
            lines,
            timeout,
            what: args.join(" "),
        })
    }

    /// The next line the child prints, within the timeout.
    pub(crate) fn line(&mut self) -> Result<String> {
        match self.lines.recv_timeout(self.timeout) {
            Ok(l) => Ok(l),
            Err(RecvTimeoutError::Timeout) => {
                self.kill();
                bail!(
                    "child `{}` sent nothing for {:?}; killed",
                    self.what,
                    self.timeout
                )
            }
            Err(RecvTimeoutError::Disconnected) => {
                let status = self.child.wait().ok();
                bail!("child `{}` exited early ({status:?})", self.what)
            }
        }
    }

    /// Waits for the line `want`.
    pub(crate) fn expect(&mut self, want: &str) -> Result<()> {
        let got = self.line()?;
        if got != want {
            self.kill();
            bail!("child `{}` said {got:?}, expected {want:?}", self.what);
        }
        Ok(())
    }

    /// Waits for the child to exit successfully.
    pub(crate) fn finish(mut self) -> Result<()> {
        let deadline = std::time::Instant::now() + self.timeout;
        loop {
            if let Some(status) = self.child.try_wait()? {
                if status.success() {
                    return Ok(());
                }
                bail!("child `{}` failed: {status}", self.what);
            }
            if std::time::Instant::now() > deadline {
                self.kill();
                bail!(
                    "child `{}` did not exit within {:?}; killed",
                    self.what,
                    self.timeout
                );
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }

    fn kill(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Drop for ChildProc {
    fn drop(&mut self) {
        if !matches!(self.child.try_wait(), Ok(Some(_))) {
            self.kill();
        }
    }
}
