//! Opening a Zenoh session from our `[zenoh]` settings: a zenoh config file (TLS, access
//! control, anything zenoh supports) is the base, our keys are applied on top, and multicast
//! scouting is always set explicitly (off by default) so nothing is announced off-machine.

use crate::config::{ZenohConfig, ZenohMode};

/// The local default endpoint when neither our settings nor a config file name one.
pub const DEFAULT_LISTEN: &str = "tcp/127.0.0.1:7447";

/// Why a Zenoh session could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum ZenohError {
    /// The zenoh config file was unreadable or invalid.
    #[error("zenoh config file {path}: {why}")]
    ConfigFile { path: String, why: String },
    /// A setting was rejected by zenoh (e.g. a malformed endpoint).
    #[error("zenoh setting `{key}` = {value} rejected: {why}")]
    Setting { key: String, value: String, why: String },
    /// The session did not open (port in use, router unreachable...).
    #[error(
        "cannot open the zenoh session ({mode} mode, listen {listen}, connect {connect}): {why}"
    )]
    Open { mode: String, listen: String, connect: String, why: String },
    /// A declaration on an open session failed.
    #[error("zenoh {what}: {why}")]
    Declare { what: String, why: String },
}

fn set(c: &mut zenoh::Config, key: &str, value: String) -> Result<(), ZenohError> {
    c.insert_json5(key, &value).map_err(|e| ZenohError::Setting {
        key: key.into(),
        value,
        why: e.to_string(),
    })
}

fn json_list(items: &[String]) -> String {
    serde_json::to_string(items).unwrap_or_else(|_| "[]".into())
}

/// Build the zenoh configuration.
pub fn build_config(z: &ZenohConfig) -> Result<zenoh::Config, ZenohError> {
    let mut c = match &z.config_file {
        Some(path) => zenoh::Config::from_file(path).map_err(|e| ZenohError::ConfigFile {
            path: path.display().to_string(),
            why: e.to_string(),
        })?,
        None => zenoh::Config::default(),
    };
    let from_file = z.config_file.is_some();
    match (z.mode, from_file) {
        (Some(m), _) => set(&mut c, "mode", mode_json(m))?,
        (None, false) => set(&mut c, "mode", mode_json(ZenohMode::Peer))?,
        (None, true) => {}
    }
    match (&z.listen, from_file) {
        (Some(l), _) => set(&mut c, "listen/endpoints", json_list(l))?,
        (None, false) => set(&mut c, "listen/endpoints", json_list(&[DEFAULT_LISTEN.into()]))?,
        (None, true) => {}
    }
    if let Some(l) = &z.connect {
        set(&mut c, "connect/endpoints", json_list(l))?;
    }
    set(&mut c, "scouting/multicast/enabled", z.multicast_scouting.to_string())?;
    Ok(c)
}

fn mode_json(m: ZenohMode) -> String {
    match m {
        ZenohMode::Peer => "\"peer\"".into(),
        ZenohMode::Client => "\"client\"".into(),
    }
}

/// Open a session with these settings.
pub async fn open(z: &ZenohConfig) -> Result<zenoh::Session, ZenohError> {
    let c = build_config(z)?;
    let show = |k: &str| c.get_json(k).unwrap_or_else(|_| "?".into());
    let (mode, listen, connect) =
        (show("mode"), show("listen/endpoints"), show("connect/endpoints"));
    zenoh::open(c).await.map_err(|e| ZenohError::Open { mode, listen, connect, why: e.to_string() })
}

/// Map a declaration error.
pub fn declare_err(what: impl Into<String>) -> impl FnOnce(zenoh::Error) -> ZenohError {
    let what = what.into();
    move |e| ZenohError::Declare { what, why: e.to_string() }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_listen_locally_without_scouting() {
        let c = build_config(&ZenohConfig::default()).unwrap();
        assert_eq!(c.get_json("mode").unwrap(), "\"peer\"");
        assert!(c.get_json("listen/endpoints").unwrap().contains("tcp/127.0.0.1:7447"));
        assert_eq!(c.get_json("scouting/multicast/enabled").unwrap(), "false");
    }

    #[test]
    fn a_config_file_is_the_base_and_our_keys_win() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("z.json5");
        std::fs::write(
            &path,
            r#"{ mode: "client", connect: { endpoints: ["tcp/127.0.0.1:1"] },
                 scouting: { multicast: { enabled: true } } }"#,
        )
        .unwrap();
        let z = ZenohConfig { config_file: Some(path.clone()), ..ZenohConfig::default() };
        let c = build_config(&z).unwrap();
        assert_eq!(c.get_json("mode").unwrap(), "\"client\"");
        assert!(c.get_json("connect/endpoints").unwrap().contains("tcp/127.0.0.1:1"));
        // Scouting is always ours: off unless asked for.
        assert_eq!(c.get_json("scouting/multicast/enabled").unwrap(), "false");
        let z = ZenohConfig {
            config_file: Some(path),
            connect: Some(vec!["tcp/127.0.0.1:2".into()]),
            ..ZenohConfig::default()
        };
        assert!(build_config(&z).unwrap().get_json("connect/endpoints").unwrap().contains(":2"));
    }

    #[test]
    fn bad_files_and_endpoints_are_reported() {
        let z = ZenohConfig {
            config_file: Some("/nonexistent/z.json5".into()),
            ..ZenohConfig::default()
        };
        assert!(build_config(&z).unwrap_err().to_string().contains("/nonexistent/z.json5"));
        let z = ZenohConfig { listen: Some(vec!["nonsense".into()]), ..ZenohConfig::default() };
        let e = build_config(&z).unwrap_err().to_string();
        assert!(e.contains("listen/endpoints"), "{e}");
    }
}
