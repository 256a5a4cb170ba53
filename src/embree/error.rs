//! Embree's error codes and messages as a typed Rust error.

use embree_sys as sys;
use std::fmt;

/// Embree's `RTCError` codes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ErrorCode {
    Unknown,
    InvalidArgument,
    InvalidOperation,
    OutOfMemory,
    UnsupportedCpu,
    Cancelled,
    /// A code this wrapper does not know (a newer Embree).
    Other(u32),
}

impl ErrorCode {
    pub(crate) fn from_raw(code: sys::RTCError) -> Option<Self> {
        Some(match code {
            sys::RTCError::RTC_ERROR_NONE => return None,
            sys::RTCError::RTC_ERROR_UNKNOWN => Self::Unknown,
            sys::RTCError::RTC_ERROR_INVALID_ARGUMENT => Self::InvalidArgument,
            sys::RTCError::RTC_ERROR_INVALID_OPERATION => Self::InvalidOperation,
            sys::RTCError::RTC_ERROR_OUT_OF_MEMORY => Self::OutOfMemory,
            sys::RTCError::RTC_ERROR_UNSUPPORTED_CPU => Self::UnsupportedCpu,
            sys::RTCError::RTC_ERROR_CANCELLED => Self::Cancelled,
            other => Self::Other(other.0),
        })
    }
}

impl fmt::Display for ErrorCode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Unknown => f.write_str("RTC_ERROR_UNKNOWN"),
            Self::InvalidArgument => f.write_str("RTC_ERROR_INVALID_ARGUMENT"),
            Self::InvalidOperation => f.write_str("RTC_ERROR_INVALID_OPERATION"),
            Self::OutOfMemory => f.write_str("RTC_ERROR_OUT_OF_MEMORY"),
            Self::UnsupportedCpu => f.write_str("RTC_ERROR_UNSUPPORTED_CPU"),
            Self::Cancelled => f.write_str("RTC_ERROR_CANCELLED"),
            Self::Other(c) => write!(f, "RTCError({c})"),
        }
    }
}

/// An error reported by Embree, or a request the wrapper refused before calling Embree.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum Error {
    /// `rtcNewDevice` failed. Embree 3 keeps no message for this case (only the code); Embree 4.3
    /// and later give one.
    #[error("Embree could not create a device with config {config:?}: {code}: {message}")]
    DeviceCreation {
        config: String,
        code: ErrorCode,
        message: String,
    },
    /// Embree reported an error through the device's error callback.
    #[error("Embree error during {during}: {code}: {message}")]
    Embree {
        during: &'static str,
        code: ErrorCode,
        message: String,
    },
    /// The build needed more memory than the device's limit (see [`crate::embree::Device::with_memory_limit`]).
    #[error(
        "building the acceleration structure needs more than the memory limit of {limit} bytes"
    )]
    MemoryLimit { limit: usize },
    /// The config string holds a NUL byte, which cannot cross into C.
    #[error("the Embree config string {0:?} contains a NUL byte")]
    NulInConfig(String),
    /// A mesh the wrapper refused to hand to Embree.
    #[error("invalid mesh: {0}")]
    InvalidMesh(String),
    /// An instance the wrapper refused to hand to Embree (a transform that is not finite and
    /// invertible, a scene of another device).
    #[error("invalid instance: {0}")]
    InvalidInstance(String),
    /// A query form this Embree build or CPU does not provide.
    #[error("unsupported: {0}")]
    Unsupported(String),
}
