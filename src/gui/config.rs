//! The GUI's own small settings file (`gui.json` under the user's config
//! directory): recent captures, the theme, and where the last session was
//! autosaved. Unreadable files are ignored (defaults), never fatal.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

const CONFIG_FILE: &str = "gui.json";
const AUTOSAVE_FILE: &str = "last_session.json";
const MAX_RECENT: usize = 10;

/// What the GUI remembers between runs.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct GuiConfig {
    /// Most recent first.
    pub recent_captures: Vec<PathBuf>,
    pub dark: Option<bool>,
    /// The session to reopen on start.
    pub last_session: Option<PathBuf>,
}

/// The config file and its directory.
#[derive(Debug, Clone)]
pub struct ConfigStore {
    pub dir: PathBuf,
    pub config: GuiConfig,
}

/// `$DUAL_LIDAR_CALIB_CONFIG_DIR`, else `$XDG_CONFIG_HOME/dual-lidar-calib`,
/// else `$HOME/.config/dual-lidar-calib`.
pub fn default_config_dir() -> Option<PathBuf> {
    let env = |name: &str| {
        std::env::var_os(name)
            .filter(|v| !v.is_empty())
            .map(PathBuf::from)
    };
    env("DUAL_LIDAR_CALIB_CONFIG_DIR")
        .or_else(|| env("XDG_CONFIG_HOME").map(|d| d.join("dual-lidar-calib")))
        .or_else(|| env("HOME").map(|d| d.join(".config").join("dual-lidar-calib")))
}

impl ConfigStore {
    /// Reads `gui.json` in `dir` (defaults when missing or unreadable).
    pub fn open(dir: &Path) -> Self {
        let config = std::fs::read_to_string(dir.join(CONFIG_FILE))
            .ok()
            .and_then(|text| serde_json::from_str(&text).ok())
            .unwrap_or_default();
        ConfigStore {
            dir: dir.to_path_buf(),
            config,
        }
    }

    /// Where the session is autosaved on quit.
    pub fn autosave_path(&self) -> PathBuf {
        self.dir.join(AUTOSAVE_FILE)
    }

    /// The session to restore on start, if its file exists.
    pub fn session_to_restore(&self) -> Option<PathBuf> {
        self.config.last_session.clone().filter(|p| p.exists())
    }

    pub fn add_recent(&mut self, path: &Path) {
        let path = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf());
        self.config.recent_captures.retain(|p| p != &path);
        self.config.recent_captures.insert(0, path);
        self.config.recent_captures.truncate(MAX_RECENT);
    }

    /// The config file's text and path, for writing (off the UI thread).
    pub fn to_write(&self) -> (PathBuf, String) {
        let text = serde_json::to_string_pretty(&self.config).unwrap_or_default();
        (self.dir.join(CONFIG_FILE), text)
    }

    /// Writes the config file (creating its directory).
    pub fn write(path: &Path, text: &str) -> crate::Result<()> {
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).map_err(|e| crate::Error::io(dir, e))?;
        }
        crate::io::write_atomic(path, text.as_bytes())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn config_round_trips_and_recent_list_is_bounded() {
        let dir = tempfile::tempdir().unwrap();
        let mut store = ConfigStore::open(dir.path());
        assert_eq!(store.config, GuiConfig::default());
        for i in 0..12 {
            store.add_recent(Path::new(&format!("/no/such/placement_{i}")));
        }
        store.add_recent(Path::new("/no/such/placement_3"));
        assert_eq!(store.config.recent_captures.len(), MAX_RECENT);
        assert_eq!(
            store.config.recent_captures[0],
            PathBuf::from("/no/such/placement_3")
        );
        store.config.dark = Some(false);
        let (path, text) = store.to_write();
        ConfigStore::write(&path, &text).unwrap();
        let back = ConfigStore::open(dir.path());
        assert_eq!(back.config, store.config);
        std::fs::write(dir.path().join(CONFIG_FILE), "{").unwrap();
        assert_eq!(ConfigStore::open(dir.path()).config, GuiConfig::default());
    }
}
