//! What an iceoryx2 prefix leaves on the machine: files in `/dev/shm` and in iceoryx2's root
//! directory (`/tmp/iceoryx2` by default) whose names start with the prefix.
//!
//! iceoryx2 keeps one 16-byte file per prefix on purpose, the counter of node ids
//! (`<prefix>…_node.…global_mgmt`): [`leftovers`] does not count it, [`remove_node_id_counter`]
//! removes it when a run with a prefix of its own is over.

use std::path::{Path, PathBuf};

use iceoryx2::config::Config;
use iceoryx2::prelude::SemanticString;

/// Where iceoryx2 keeps shared memory on Linux.
pub const SHM_DIR: &str = "/dev/shm";

/// iceoryx2's root directory for `config`.
pub fn root_dir(config: &Config) -> PathBuf {
    PathBuf::from(String::from_utf8_lossy(config.global.root_path().as_bytes()).into_owned())
}

/// The prefix of `config`.
pub fn prefix(config: &Config) -> String {
    config.global.prefix.to_string()
}

fn is_node_id_counter(path: &Path) -> bool {
    path.extension().is_some_and(|e| e == "global_mgmt")
}

/// Every file of `prefix` under `dirs` (searched two levels deep).
fn files_of(prefix: &str, dirs: &[PathBuf]) -> Vec<PathBuf> {
    fn scan(dir: &Path, prefix: &str, depth: u32, found: &mut Vec<PathBuf>) {
        for entry in std::fs::read_dir(dir).into_iter().flatten().flatten() {
            let path = entry.path();
            let name = entry.file_name();
            let ours = name.to_string_lossy().starts_with(prefix);
            if path.is_dir() {
                if ours {
                    found.push(path.clone());
                }
                if depth > 0 {
                    scan(&path, prefix, depth - 1, found);
                }
            } else if ours {
                found.push(path);
            }
        }
    }
    let mut found = Vec::new();
    for dir in dirs {
        scan(dir, prefix, 2, &mut found);
    }
    found.sort();
    found
}

fn dirs(config: &Config) -> Vec<PathBuf> {
    vec![PathBuf::from(SHM_DIR), root_dir(config)]
}

/// Files of `config`'s prefix that are still there, apart from the node-id counter.
pub fn leftovers(config: &Config) -> Vec<PathBuf> {
    files_of(&prefix(config), &dirs(config))
        .into_iter()
        .filter(|p| !is_node_id_counter(p))
        .collect()
}

/// Removes the node-id counter of `config`'s prefix (only for a prefix that nothing else
/// uses, such as the demo's own).
pub fn remove_node_id_counter(config: &Config) {
    for path in files_of(&prefix(config), &dirs(config)) {
        if is_node_id_counter(&path) {
            let _ = std::fs::remove_file(&path);
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn finds_the_files_of_a_prefix_and_leaves_the_counter_out() {
        let dir = std::env::temp_dir().join(format!("ins-shm-test-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("services")).unwrap();
        for name in [
            "pfx_a_1.data",
            "pfx_a_node.0_10_0.global_mgmt",
            "other_1.data",
            "services/pfx_a_2.service",
        ] {
            std::fs::write(dir.join(name), b"x").unwrap();
        }
        let found: Vec<String> = files_of("pfx_a", std::slice::from_ref(&dir))
            .iter()
            .filter(|p| !is_node_id_counter(p))
            .map(|p| p.strip_prefix(&dir).unwrap().display().to_string())
            .collect();
        assert_eq!(found, ["pfx_a_1.data", "services/pfx_a_2.service"]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_root_and_prefix_come_from_the_configuration() {
        let config = ins_ipc::iceoryx2_config(&Default::default(), Some("shmtest")).unwrap();
        assert_eq!(prefix(&config), "shmtest");
        assert!(root_dir(&config).is_absolute());
    }
}
