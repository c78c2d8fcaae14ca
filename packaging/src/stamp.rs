//! The one time stamp of a packaging run: the commit time, so that two builds of one commit
//! give byte-identical archives (`SOURCE_DATE_EPOCH`, the reproducible-builds convention,
//! else `git log -1 --format=%ct` in the workspace root).

use std::path::Path;
use std::process::Command;

use time::format_description::well_known::Rfc3339;
use time::OffsetDateTime;

/// Seconds since 1970-01-01 UTC, and where the value came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Stamp {
    pub epoch: i64,
    pub source: &'static str,
}

/// `SOURCE_DATE_EPOCH` if set (an invalid value is an error, never ignored), else the time
/// of the last commit of `root`; `None` when neither is available (not a git checkout).
pub fn source_date(root: &Path) -> Result<Option<Stamp>, String> {
    if let Some(v) = std::env::var_os("SOURCE_DATE_EPOCH").filter(|v| !v.is_empty()) {
        let text = v.to_string_lossy();
        let epoch = text
            .trim()
            .parse::<i64>()
            .map_err(|_| format!("SOURCE_DATE_EPOCH={text:?} is not a number of seconds"))?;
        return Ok(Some(Stamp {
            epoch,
            source: "SOURCE_DATE_EPOCH",
        }));
    }
    let out = Command::new("git")
        .arg("-C")
        .arg(root)
        .args(["log", "-1", "--format=%ct"])
        .output();
    match out {
        Ok(o) if o.status.success() => {
            let text = String::from_utf8_lossy(&o.stdout);
            let epoch = text
                .trim()
                .parse::<i64>()
                .map_err(|_| format!("git log -1 --format=%ct printed {text:?}"))?;
            Ok(Some(Stamp {
                epoch,
                source: "the last commit",
            }))
        }
        _ => Ok(None),
    }
}

/// The `xs:dateTime` of `epoch` in UTC, e.g. `2026-12-18T21:40:00Z`.
pub fn xml_date_time(epoch: i64) -> Result<String, String> {
    OffsetDateTime::from_unix_timestamp(epoch)
        .map_err(|e| format!("time stamp {epoch}: {e}"))?
        .format(&Rfc3339)
        .map_err(|e| format!("time stamp {epoch}: {e}"))
}

/// The zip entries' modification time for `epoch` (UTC; zip has no time zone), clamped to
/// the format's range 1980-2107.
pub fn zip_date_time(epoch: Option<i64>) -> zip::DateTime {
    let Some(t) = epoch.and_then(|e| OffsetDateTime::from_unix_timestamp(e).ok()) else {
        return zip::DateTime::default();
    };
    zip::DateTime::from_date_and_time(
        t.year().clamp(1980, 2107) as u16,
        t.month() as u8,
        t.day(),
        t.hour(),
        t.minute(),
        t.second(),
    )
    .unwrap_or_default()
}
