//! Messages to the importer's logger callback, filtered by `loggingOn` and the categories
//! enabled with `fmi2SetDebugLogging`.
//!
//! Policy: fmi2Error and fmi2Fatal messages are always sent (they are what an importer shows
//! when a call fails); warnings, discards and info only when `loggingOn` is true and their
//! category (or `logAll`) is enabled. With `fmi2SetDebugLogging(.., nCategories = 0, ..)`
//! every category is enabled. A NULL logger means no messages, never a crash.

#![allow(non_upper_case_globals)] // FMI constants in patterns, spelled as in the headers

use std::ffi::{c_char, CString};

use model_description::LogCategory;

use crate::ffi::*;
use crate::model::{LogLevel, Logger};

/// Category of info messages (state changes, model info).
pub const LOG_EVENTS: &str = "logEvents";
pub const LOG_STATUS_WARNING: &str = "logStatusWarning";
pub const LOG_STATUS_DISCARD: &str = "logStatusDiscard";
pub const LOG_STATUS_ERROR: &str = "logStatusError";
pub const LOG_STATUS_FATAL: &str = "logStatusFatal";
pub const LOG_ALL: &str = "logAll";

/// The log categories this layer uses, for a model's `ModelDescription::log_categories`
/// (the names are those of the FMI 2.0 standard, sec. 2.2.4).
pub fn standard_log_categories() -> Vec<LogCategory> {
    vec![
        LogCategory {
            name: LOG_EVENTS,
            description: "Log events: instantiation, mode changes, reset, model information",
        },
        LogCategory {
            name: LOG_STATUS_WARNING,
            description: "Log messages of calls that return fmi2Warning",
        },
        LogCategory {
            name: LOG_STATUS_DISCARD,
            description: "Log messages of calls that return fmi2Discard",
        },
        LogCategory {
            name: LOG_STATUS_ERROR,
            description: "Log messages of calls that return fmi2Error (always logged)",
        },
        LogCategory {
            name: LOG_STATUS_FATAL,
            description: "Log messages of calls that return fmi2Fatal (always logged)",
        },
        LogCategory {
            name: LOG_ALL,
            description: "Log everything",
        },
    ]
}

/// The category a message of this status goes to.
fn category_of(status: fmi2Status) -> &'static str {
    match status {
        fmi2OK => LOG_EVENTS,
        fmi2Warning => LOG_STATUS_WARNING,
        fmi2Discard => LOG_STATUS_DISCARD,
        fmi2Fatal => LOG_STATUS_FATAL,
        _ => LOG_STATUS_ERROR,
    }
}

/// A C string from arbitrary text (interior NULs become '?').
fn c_text(text: &str) -> CString {
    CString::new(text.replace('\0', "?")).unwrap_or_default()
}

/// An instance's logging configuration: the importer's callback and the filter.
#[derive(Debug)]
pub(crate) struct LogConfig {
    logger: fmi2CallbackLogger,
    env: fmi2ComponentEnvironment,
    name: CString,
    pub(crate) logging_on: bool,
    /// `None`: every category enabled; else the names given to `fmi2SetDebugLogging`.
    pub(crate) enabled: Option<Vec<String>>,
}

impl LogConfig {
    pub(crate) fn new(functions: &fmi2CallbackFunctions, name: &str, logging_on: bool) -> Self {
        LogConfig {
            logger: functions.logger,
            env: functions.componentEnvironment,
            name: c_text(name),
            logging_on,
            enabled: None,
        }
    }

    fn wants(&self, status: fmi2Status) -> bool {
        if status == fmi2Error || status == fmi2Fatal {
            return true;
        }
        if !self.logging_on {
            return false;
        }
        match &self.enabled {
            None => true,
            Some(names) => names
                .iter()
                .any(|n| n == LOG_ALL || n == category_of(status)),
        }
    }

    /// Send `msg` with `status` to the importer, if it has a logger and wants the category.
    pub(crate) fn log(&self, status: fmi2Status, msg: &str) {
        let Some(logger) = self.logger else { return };
        if !self.wants(status) {
            return;
        }
        let category = c_text(category_of(status));
        let text = c_text(msg);
        const FORMAT: &[u8] = b"%s\0";
        // SAFETY: the importer gave us this callback; every pointer is a valid NUL-terminated
        // string alive for the call, and the message is passed as the argument of "%s".
        unsafe {
            logger(
                self.env,
                self.name.as_ptr(),
                status,
                category.as_ptr(),
                FORMAT.as_ptr() as *const c_char,
                text.as_ptr(),
            )
        }
    }

    pub(crate) fn error(&self, msg: &str) {
        self.log(fmi2Error, msg)
    }

    pub(crate) fn info(&self, msg: &str) {
        self.log(fmi2OK, msg)
    }
}

/// The [`Logger`] a model method gets: its messages go through the instance's filter.
pub(crate) struct ModelLog<'a>(pub(crate) &'a LogConfig);

impl Logger for ModelLog<'_> {
    fn log(&mut self, level: LogLevel, msg: &str) {
        let status = match level {
            LogLevel::Info => fmi2OK,
            LogLevel::Warning => fmi2Warning,
            LogLevel::Error => fmi2Error,
        };
        self.0.log(status, msg)
    }
}
