//! Removing what crashed processes left behind, so a stale node never blocks the next run.
//!
//! iceoryx2 0.10's own cleanup (`DeadNodeView::try_remove_stale_resources`) gives up on a
//! node killed while it was being created or torn down: 60 actor processes SIGKILLed 0–90 ms
//! after start left 13 node folders and 2 service configs that no later cleanup removed
//! (measured with the sweep disabled: make a run folder with `spawn-actors -n 1 --task
//! three-way --method random --episodes 2 --out R`, then 60 times start `spawn-actors actor
//! --manifest R/manifest.json --id 0 --incarnation 9` in the background, `sleep 0.0$((RANDOM
//! % 10))`, `kill -9` it; count the entries of `/tmp/iceoryx2/nodes`) — folders
//! holding only the node's details (no monitor yet, so iceoryx2 does not list the node at all)
//! and dead nodes whose cleanup fails with an internal error (a service tag without node
//! details), plus static service configs that no node tags. (Upstream knows both: dead-node
//! port tags, iceoryx2 #1967; orphaned service configs, #1584.) The sweep here removes those
//! leftovers: a node folder is stale when iceoryx2 does not call its node alive and nothing
//! in it changed for `STALE_AFTER` (creating a node takes milliseconds; a dead node's
//! cleanup by iceoryx2, which may be under way in another process, as long); a service's
//! static config is stale when no remaining node holds a tag of it and it is as old.

use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::time::{Duration, SystemTime};

use iceoryx2::node::NodeView;
use iceoryx2::prelude::*;

/// How long a node folder that iceoryx2 does not call alive must have been left unchanged
/// before the sweep removes it.
pub const STALE_AFTER: Duration = Duration::from_secs(30);

/// Removes the resources of every dead node on this host, and the leftovers of nodes that
/// died while being created or torn down; returns how many nodes were removed. Live nodes
/// also clean up dead ones when opening services (iceoryx2's default); call this once at
/// process start to be independent of that.
pub fn remove_dead_nodes<S: iceoryx2::service::Service>() -> usize {
    let cfg = Config::global_config();
    let mut removed = 0;
    let mut alive = HashSet::new();
    let _ = Node::<S>::list(cfg, |state| {
        match state {
            NodeState::Alive(view) => {
                alive.insert(view.id().value());
            }
            NodeState::Dead(view) => {
                if view.try_remove_stale_resources().is_ok() {
                    removed += 1;
                }
            }
            NodeState::Inaccessible(_) | NodeState::Undefined(_) => {}
        }
        CallbackProgression::Continue
    });
    let g = &cfg.global;
    let layout = Layout {
        nodes: to_path(&g.node_dir()),
        services: to_path(&g.service_dir()),
        prefix: String::from_utf8_lossy(g.prefix.as_bytes()).into_owned(),
        monitor_suffix: String::from_utf8_lossy(g.node.monitor_suffix.as_bytes()).into_owned(),
        service_tag_suffix: String::from_utf8_lossy(g.node.service_tag_suffix.as_bytes())
            .into_owned(),
        static_suffix: String::from_utf8_lossy(g.service.static_config_storage_suffix.as_bytes())
            .into_owned(),
    };
    removed + sweep(&layout, &alive, SystemTime::now(), STALE_AFTER)
}

fn to_path(p: &iceoryx2::prelude::Path) -> PathBuf {
    PathBuf::from(String::from_utf8_lossy(p.as_bytes()).into_owned())
}

/// Where iceoryx2 keeps node and service files, and how it names them.
#[derive(Debug, Clone)]
struct Layout {
    nodes: PathBuf,
    services: PathBuf,
    prefix: String,
    monitor_suffix: String,
    service_tag_suffix: String,
    static_suffix: String,
}

/// Removes node folders (named by the node's id in decimal) that are not `alive` and have
/// been unchanged for `stale_after`, with their monitor files; then the static service
/// configs unchanged for `stale_after` that no remaining node tags. Returns the node folders
/// removed.
fn sweep(l: &Layout, alive: &HashSet<u128>, now: SystemTime, stale_after: Duration) -> usize {
    let Ok(entries) = std::fs::read_dir(&l.nodes) else {
        return 0;
    };
    let mut kept_tags = HashSet::new();
    let mut monitors = Vec::new();
    for e in entries.flatten() {
        let dir = e.path();
        let Some(id) = dir
            .file_name()
            .and_then(|n| n.to_str())
            .and_then(|n| n.parse::<u128>().ok())
        else {
            continue;
        };
        if !dir.is_dir() {
            continue;
        }
        // A dead node whose cleanup failed now may be mid-cleanup by another process (every
        // node cleans dead ones when it opens a service): its folder goes only once it has
        // been left alone as long, or its ports would stay counted in their services.
        let stale = !alive.contains(&id) && unchanged_for(&dir, now) >= Some(stale_after);
        if stale && std::fs::remove_dir_all(&dir).is_ok() {
            monitors.push(format!("{}{id}{}", l.prefix, l.monitor_suffix));
        } else {
            kept_tags.extend(service_tags(&dir, &l.service_tag_suffix));
        }
    }
    let removed = monitors.len();
    // The removed nodes' monitor files (the monitor and its `_context`, `_owner_lock`), in
    // one pass over the folder.
    if !monitors.is_empty()
        && let Ok(files) = std::fs::read_dir(&l.nodes)
    {
        for f in files.flatten() {
            if f.file_name()
                .to_str()
                .is_some_and(|n| monitors.iter().any(|m| n.starts_with(m.as_str())))
            {
                let _ = std::fs::remove_file(f.path());
            }
        }
    }
    let Ok(services) = std::fs::read_dir(&l.services) else {
        return removed;
    };
    for f in services.flatten() {
        let path = f.path();
        let hash = f.file_name().to_str().and_then(|n| {
            n.strip_prefix(l.prefix.as_str())?
                .strip_suffix(l.static_suffix.as_str())
                .map(str::to_owned)
        });
        if let Some(hash) = hash
            && !kept_tags.contains(&hash)
            && unchanged_for(&path, now) >= Some(stale_after)
        {
            let _ = std::fs::remove_file(&path);
        }
    }
    removed
}

/// The service hashes a node folder holds tags of.
fn service_tags(dir: &Path, suffix: &str) -> Vec<String> {
    let Ok(files) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    files
        .flatten()
        .filter_map(|f| {
            let name = f.file_name().into_string().ok()?;
            let stem = name.strip_suffix(suffix)?;
            Some(stem.split_once('_').map_or(stem, |(_, h)| h).to_owned())
        })
        .collect()
}

/// How long since anything in `dir` (or the folder itself, or the file `dir`) last changed.
fn unchanged_for(dir: &Path, now: SystemTime) -> Option<Duration> {
    let mut newest = std::fs::metadata(dir).ok()?.modified().ok()?;
    if let Ok(files) = std::fs::read_dir(dir) {
        for f in files.flatten() {
            if let Some(t) = f.metadata().ok().and_then(|m| m.modified().ok()) {
                newest = newest.max(t);
            }
        }
    }
    now.duration_since(newest).ok().or(Some(Duration::ZERO))
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    fn layout(root: &Path) -> Layout {
        Layout {
            nodes: root.join("nodes"),
            services: root.join("services"),
            prefix: "iox2_".into(),
            monitor_suffix: ".node_monitor".into(),
            service_tag_suffix: ".service_tag".into(),
            static_suffix: ".service".into(),
        }
    }

    fn touch(p: &Path) {
        std::fs::write(p, b"").unwrap();
    }

    /// The leftovers measured after SIGKILLs (see the module docs), rebuilt in a scratch
    /// root: a details-only folder, a dead node's folder with service tags and its monitor
    /// files, a live node sharing one service, an untagged service, and a node folder and a
    /// service too fresh to judge.
    #[test]
    fn sweep_removes_stale_nodes_and_services_only_they_used() {
        let root = std::env::temp_dir().join(format!("cleanup-sweep-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        let l = layout(&root);
        std::fs::create_dir_all(&l.services).unwrap();
        let node = |id: u128, files: &[&str]| {
            let d = l.nodes.join(id.to_string());
            std::fs::create_dir_all(&d).unwrap();
            for f in files {
                touch(&d.join(f));
            }
            d
        };
        let details_only = node(11, &["iox2_node.details"]);
        let dead = node(22, &["iox2_aaaa.service_tag", "iox2_bbbb.service_tag"]);
        for s in [
            ".node_monitor",
            ".node_monitor_context",
            ".node_monitor_owner_lock",
        ] {
            touch(&l.nodes.join(format!("iox2_22{s}")));
        }
        let live = node(33, &["iox2_node.details", "iox2_bbbb.service_tag"]);
        let fresh = node(44, &["iox2_node.details"]);
        touch(&l.services.join("iox2_aaaa.service"));
        touch(&l.services.join("iox2_bbbb.service"));
        touch(&l.services.join("iox2_cccc.service"));
        touch(&l.nodes.join("not-a-node"));

        let alive: HashSet<u128> = [33].into();
        // "Now" 60 s ahead makes every folder but the freshly touched one old enough.
        std::thread::sleep(Duration::from_millis(300));
        touch(&fresh.join("iox2_node.details"));
        touch(&l.services.join("iox2_dddd.service"));
        let now = SystemTime::now() + Duration::from_secs(60);
        let fresh_age = unchanged_for(&fresh, now).unwrap();
        let limit = fresh_age + Duration::from_millis(150);
        assert_eq!(sweep(&l, &alive, now, limit), 2);
        assert!(!details_only.exists() && !dead.exists());
        assert!(live.exists() && fresh.exists());
        assert!(!l.nodes.join("iox2_22.node_monitor").exists());
        assert!(!l.nodes.join("iox2_22.node_monitor_owner_lock").exists());
        // aaaa was used only by the dead node, cccc by none; bbbb is still the live node's,
        // dddd too new to judge.
        assert!(!l.services.join("iox2_aaaa.service").exists());
        assert!(!l.services.join("iox2_cccc.service").exists());
        assert!(l.services.join("iox2_bbbb.service").exists());
        assert!(l.services.join("iox2_dddd.service").exists());
        assert!(l.nodes.join("not-a-node").exists());
        // Nothing stale left: a second sweep removes nothing.
        assert_eq!(sweep(&l, &alive, now, limit), 0);
        let _ = std::fs::remove_dir_all(&root);
    }
}
