//! The supervisors' child processes (the learner host's and an actor host's alike): which
//! role a child has, how it is started (its own process group, SIGTERM when its supervisor
//! dies), stopped and reaped; and the run folder's absolute path and fresh run ids.

use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use crate::episode_log::open_append;
use crate::error::RuntimeError;
use crate::signals;
use crate::spec::MANIFEST;

/// Restarts allowed per process before the run is given up.
pub const MAX_RESTARTS: u32 = 10;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Role {
    Learner,
    Curriculum,
    Actor(u16),
}

impl Role {
    pub(crate) fn name(self) -> String {
        match self {
            Role::Learner => "learner".into(),
            Role::Curriculum => "curriculum".into(),
            Role::Actor(i) => format!("actor-{i}"),
        }
    }
}

#[derive(Debug)]
pub(crate) struct Proc {
    pub(crate) role: Role,
    pub(crate) child: Option<Child>,
    pub(crate) incarnation: u16,
    pub(crate) restarts: u32,
    pub(crate) finished: bool,
}

/// Spawns a child of `exe` in its own process group (Ctrl-C reaches only the supervisor,
/// which then stops the children in order); it gets SIGTERM if the supervisor dies.
pub(crate) fn spawn(
    exe: &Path,
    dir: &Path,
    role: Role,
    incarnation: u16,
    resume: bool,
) -> Result<Child, RuntimeError> {
    let manifest = dir.join(MANIFEST);
    let mut cmd = Command::new(exe);
    match role {
        Role::Learner => {
            cmd.arg("learner");
            if resume {
                cmd.arg("--resume");
            }
        }
        Role::Curriculum => {
            cmd.arg("curriculum");
        }
        Role::Actor(id) => {
            cmd.args(["actor", "--id", &id.to_string(), "--incarnation"])
                .arg(incarnation.to_string());
        }
    }
    cmd.arg("--manifest").arg(&manifest);
    let logs = dir.join("logs");
    std::fs::create_dir_all(&logs).map_err(RuntimeError::io("create", &logs))?;
    let log = logs.join(format!("{}.log", role.name()));
    let f = open_append(&log)?;
    let f2 = f.try_clone().map_err(RuntimeError::io("open", &log))?;
    cmd.stdin(Stdio::null())
        .stdout(f)
        .stderr(f2)
        .process_group(0);
    let parent = std::process::id();
    // SAFETY: the closure runs in the forked child before exec and only calls `prctl`,
    // `sigprocmask`, `getppid` and `_exit`, which are async-signal-safe; it reads one
    // copied integer and touches no other memory of the parent.
    unsafe {
        cmd.pre_exec(move || {
            // Stop requests wait (pending) until the child has its handlers.
            signals::block_in_child();
            libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM);
            // The supervisor died before the line above: nobody would ever stop us.
            if u32::try_from(libc::getppid()).ok() != Some(parent) {
                libc::_exit(1);
            }
            Ok(())
        });
    }
    cmd.spawn().map_err(|source| RuntimeError::Spawn {
        role: role.name(),
        exe: exe.to_owned(),
        source,
    })
}

fn signal(child: &Child, sig: libc::c_int) {
    if let Ok(pid) = libc::pid_t::try_from(child.id()) {
        // SAFETY: plain syscall on a pid we spawned and have not reaped.
        unsafe {
            libc::kill(pid, sig);
        }
    }
}

/// Sends SIGTERM, waits up to `grace`, then SIGKILL. Returns whether it exited by itself
/// with success.
pub(crate) fn stop(p: &mut Proc, grace: Duration) -> bool {
    let Some(child) = p.child.as_mut() else {
        return true;
    };
    signal(child, libc::SIGTERM);
    let t0 = Instant::now();
    loop {
        match child.try_wait() {
            Ok(Some(status)) => {
                p.child = None;
                return status.success();
            }
            Ok(None) if t0.elapsed() < grace => std::thread::sleep(Duration::from_millis(20)),
            _ => {
                let _ = child.kill();
                let _ = child.wait();
                p.child = None;
                return false;
            }
        }
    }
}

/// The exit status of `p`'s child if it has ended (the child is then forgotten).
pub(crate) fn reap(p: &mut Proc) -> Result<Option<std::process::ExitStatus>, RuntimeError> {
    let Some(child) = p.child.as_mut() else {
        return Ok(None);
    };
    let exit = child.try_wait().map_err(|source| RuntimeError::Wait {
        role: p.role.name(),
        source,
    })?;
    if exit.is_some() {
        p.child = None;
    }
    Ok(exit)
}

pub(crate) fn absolute(p: &Path) -> Result<PathBuf, RuntimeError> {
    std::path::absolute(p).map_err(RuntimeError::io("resolve", p))
}

pub(crate) fn fresh_run_id() -> String {
    let t = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    format!("av-{}-{:x}", std::process::id(), t % 0xffff_ffff)
}
