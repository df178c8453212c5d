//! The remote-host configuration: one TOML file per side (`deploy/remote-learner.toml`,
//! `deploy/remote-actors.toml`), turned into a zenoh configuration with only what a run
//! needs: TCP, no multicast scouting or gossip, user-password authentication, a short lease
//! so that a lost host is noticed within seconds.
//!
//! Paths in the file are relative to the file's own folder.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::NetError;

/// Which side of a run this host is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// The learner host: a zenoh router that listens and checks credentials.
    Learner,
    /// An actor host: a zenoh client that connects with a user and password.
    Actors,
}

/// `[remote]` settings of one host.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields, rename_all = "kebab-case")]
pub struct RemoteConfig {
    /// Learner host: endpoints to listen on (`tcp/ADDRESS:PORT`).
    pub listen: Vec<String>,
    /// Actor host: the learner host's endpoints.
    pub connect: Vec<String>,
    /// Learner host: the accepted credentials, one `user:password` per line (keep it out of
    /// version control; `chmod 600`).
    pub users_file: Option<PathBuf>,
    /// Actor host: its user name.
    pub user: Option<String>,
    /// Actor host: a file whose first line is its password.
    pub password_file: Option<PathBuf>,
    /// Actor host: its name in the run (default: the system's host name); unique per run.
    pub host: Option<String>,
    /// Seconds without a sign of life before a link (and the host behind it) counts as
    /// gone.
    pub lease_s: f64,
    /// Learner host: seconds the slots of a lost actor host wait for a host to take them
    /// before the learner host runs them itself.
    pub rejoin_grace_s: f64,
    /// Actor host: seconds to keep trying to join before giving up.
    pub join_timeout_s: f64,
    /// Seconds between an actor host's books messages (its heartbeat).
    pub books_every_s: f64,
}

impl Default for RemoteConfig {
    fn default() -> Self {
        RemoteConfig {
            listen: Vec::new(),
            connect: Vec::new(),
            users_file: None,
            user: None,
            password_file: None,
            host: None,
            lease_s: 3.0,
            rejoin_grace_s: 30.0,
            join_timeout_s: 30.0,
            books_every_s: 1.0,
        }
    }
}

impl RemoteConfig {
    /// Reads `path` (relative paths in it are taken from its folder).
    pub fn from_file(path: &Path) -> Result<Self, NetError> {
        let text = std::fs::read_to_string(path).map_err(|source| NetError::File {
            path: path.to_owned(),
            source,
        })?;
        let mut c: RemoteConfig = toml::from_str(&text).map_err(|e| NetError::Parse {
            path: path.to_owned(),
            source: Box::new(e),
        })?;
        let base = path.parent().unwrap_or(Path::new("."));
        for p in [&mut c.users_file, &mut c.password_file]
            .into_iter()
            .flatten()
        {
            if p.is_relative() {
                *p = base.join(&*p);
            }
        }
        Ok(c)
    }

    /// Checks what `side` needs (endpoints, credentials, positive times), naming the first
    /// missing or wrong setting.
    pub fn check(&self, side: Side) -> Result<(), NetError> {
        let bad = |m: &str| Err(NetError::Config(m.to_owned()));
        for (name, v) in [
            ("lease-s", self.lease_s),
            ("rejoin-grace-s", self.rejoin_grace_s),
            ("join-timeout-s", self.join_timeout_s),
            ("books-every-s", self.books_every_s),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(NetError::Config(format!(
                    "{name} must be a positive number of seconds (got {v})"
                )));
            }
        }
        let eps = match side {
            Side::Learner => &self.listen,
            Side::Actors => &self.connect,
        };
        if eps.is_empty() {
            return bad(match side {
                Side::Learner => {
                    "the learner host needs an endpoint to listen on (--listen tcp/ADDRESS:PORT)"
                }
                Side::Actors => {
                    "an actor host needs the learner host's endpoint (--connect tcp/HOST:PORT)"
                }
            });
        }
        if let Some(e) = eps.iter().find(|e| !e.starts_with("tcp/")) {
            return Err(NetError::Config(format!(
                "endpoint {e:?}: only tcp/ADDRESS:PORT is built in"
            )));
        }
        match side {
            Side::Learner if self.users_file.is_none() => bad(
                "the learner host needs users-file (user:password lines): a remote actor can inject training data, so joining takes credentials",
            ),
            Side::Actors if self.user.is_none() || self.password_file.is_none() => {
                bad("an actor host needs user and password-file to join")
            }
            _ => Ok(()),
        }
    }

    /// The zenoh configuration of `side` (checked first).
    pub fn zenoh(&self, side: Side) -> Result<zenoh::Config, NetError> {
        self.check(side)?;
        let mut c = zenoh::Config::default();
        let mut set = |key: &'static str, value: String| {
            c.insert_json5(key, &value)
                .map_err(|source| NetError::ZenohConfig { key, source })
        };
        set("scouting/multicast/enabled", "false".into())?;
        set("scouting/gossip/enabled", "false".into())?;
        set("timestamping/enabled", "false".into())?;
        let lease_ms = (self.lease_s * 1000.0).round().max(100.0) as u64;
        set("transport/link/tx/lease", lease_ms.to_string())?;
        set("transport/link/tx/keep_alive", "4".into())?;
        match side {
            Side::Learner => {
                set("mode", json(&"router"))?;
                set("listen/endpoints", json(&self.listen))?;
                set("connect/endpoints", "[]".into())?;
                let users = self.users_file.as_ref().map(|p| p.display().to_string());
                // zenoh reads the file itself; read it here first so a missing or unreadable
                // file is this error, not a late one inside zenoh.
                if let Some(p) = &self.users_file {
                    let text = std::fs::read_to_string(p).map_err(|source| NetError::File {
                        path: p.clone(),
                        source,
                    })?;
                    if !text.lines().any(|l| l.contains(':')) {
                        return Err(NetError::Config(format!(
                            "{}: no user:password line",
                            p.display()
                        )));
                    }
                }
                set("transport/auth/usrpwd/dictionary_file", json(&users))?;
            }
            Side::Actors => {
                set("mode", json(&"client"))?;
                set("connect/endpoints", json(&self.connect))?;
                set("listen/endpoints", "[]".into())?;
                set("transport/auth/usrpwd/user", json(&self.user))?;
                set(
                    "transport/auth/usrpwd/password",
                    json(&Some(self.password()?)),
                )?;
            }
        }
        Ok(c)
    }

    /// The actor host's password: the first line of `password-file`.
    fn password(&self) -> Result<String, NetError> {
        let Some(p) = &self.password_file else {
            return Err(NetError::Config("password-file is not set".into()));
        };
        let text = std::fs::read_to_string(p).map_err(|source| NetError::File {
            path: p.clone(),
            source,
        })?;
        let pw = text.lines().next().unwrap_or("").trim().to_owned();
        if pw.is_empty() {
            return Err(NetError::Config(format!(
                "{}: the first line (the password) is empty",
                p.display()
            )));
        }
        Ok(pw)
    }

    /// The endpoints of `side`, for messages.
    pub fn endpoints(&self, side: Side) -> String {
        match side {
            Side::Learner => self.listen.join(", "),
            Side::Actors => self.connect.join(", "),
        }
    }
}

/// JSON text of a value for `insert_json5` (strings quoted and escaped).
fn json<T: Serialize + ?Sized>(v: &T) -> String {
    serde_json::to_string(v).unwrap_or_else(|_| "null".into())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(name: &str, text: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("net-config-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn each_side_names_what_it_lacks() {
        let c = RemoteConfig::default();
        let e = c.check(Side::Learner).unwrap_err().to_string();
        assert!(e.contains("listen"), "{e}");
        let c = RemoteConfig {
            listen: vec!["tcp/127.0.0.1:7447".into()],
            ..RemoteConfig::default()
        };
        let e = c.check(Side::Learner).unwrap_err().to_string();
        assert!(e.contains("users-file"), "{e}");
        let c = RemoteConfig {
            connect: vec!["udp/1.2.3.4:7447".into()],
            ..RemoteConfig::default()
        };
        let e = c.check(Side::Actors).unwrap_err().to_string();
        assert!(e.contains("tcp"), "{e}");
        let c = RemoteConfig {
            lease_s: 0.0,
            ..RemoteConfig::default()
        };
        assert!(
            c.check(Side::Actors)
                .unwrap_err()
                .to_string()
                .contains("lease-s")
        );
    }

    #[test]
    fn files_resolve_next_to_the_config_and_unknown_keys_are_refused() {
        let users = tmp("users.txt", "actors:s3cret\n");
        let cfg = tmp(
            "learner.toml",
            "listen = [\"tcp/127.0.0.1:7447\"]\nusers-file = \"users.txt\"\n",
        );
        let c = RemoteConfig::from_file(&cfg).unwrap();
        assert_eq!(c.users_file.as_deref(), Some(users.as_path()));
        assert!(c.zenoh(Side::Learner).is_ok());
        let bad = tmp("bad.toml", "listen = []\nlistne = 1\n");
        assert!(matches!(
            RemoteConfig::from_file(&bad),
            Err(NetError::Parse { .. })
        ));
    }

    #[test]
    fn an_empty_password_is_refused() {
        let pw = tmp("empty-pw", "\n");
        let c = RemoteConfig {
            connect: vec!["tcp/127.0.0.1:7447".into()],
            user: Some("actors".into()),
            password_file: Some(pw),
            ..RemoteConfig::default()
        };
        let e = c.zenoh(Side::Actors).unwrap_err().to_string();
        assert!(e.contains("empty"), "{e}");
    }
}
