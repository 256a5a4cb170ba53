//! The Embree device: a refcounted handle whose errors are captured by a callback and turned into
//! [`Error`]s after create, attach and commit (never per ray).

use super::error::{Error, ErrorCode};
use embree_sys as sys;
use std::ffi::{c_char, c_void, CStr, CString};
use std::sync::atomic::{AtomicBool, AtomicIsize, Ordering};
use std::sync::{Arc, Mutex};

/// What the error callback records: the first error since the last [`Device::check`].
#[derive(Default)]
struct ErrorSink {
    first: Mutex<Option<(ErrorCode, String)>>,
}

/// Bytes Embree has reported through the memory monitor, and the optional limit.
struct MemoryMonitor {
    in_use: AtomicIsize,
    limit: Option<usize>,
    exceeded: AtomicBool,
}

/// Owns the raw device and the boxed callback state that Embree points into. Dropped (and the
/// device released) only when the last [`Device`] clone, and so the last scene, is gone, so the
/// callbacks never see a dangling pointer.
struct DeviceInner {
    raw: sys::RTCDevice,
    errors: Box<ErrorSink>,
    memory: Box<MemoryMonitor>,
}

// SAFETY: Embree devices are thread-safe (the API may be called from any thread); the callback
// state is only touched through a Mutex and atomics.
unsafe impl Send for DeviceInner {}
// SAFETY: as above, shared access from many threads is what Embree's device is designed for.
unsafe impl Sync for DeviceInner {}

impl Drop for DeviceInner {
    fn drop(&mut self) {
        // SAFETY: `raw` came from rtcNewDevice and this is its only owner; every scene holds a
        // `Device` clone, so no scene outlives this release.
        unsafe { sys::rtcReleaseDevice(self.raw) };
    }
}

/// An Embree device. Cloning shares it (the handle is reference counted).
#[derive(Clone)]
pub struct Device {
    inner: Arc<DeviceInner>,
}

impl std::fmt::Debug for Device {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Device")
            .field("embree", &super::version())
            .finish()
    }
}

/// Embree's error callback. Must not unwind into C: everything it does is infallible or caught.
unsafe extern "C" fn on_error(user: *mut c_void, code: sys::RTCError, message: *const c_char) {
    let _ = std::panic::catch_unwind(|| {
        let Some(code) = ErrorCode::from_raw(code) else {
            return;
        };
        let text = if message.is_null() {
            String::new()
        } else {
            // SAFETY: Embree passes a NUL-terminated string valid for the duration of the call.
            unsafe { CStr::from_ptr(message) }
                .to_string_lossy()
                .into_owned()
        };
        // SAFETY: `user` is the address of the ErrorSink boxed in DeviceInner, which outlives the
        // device and therefore every callback.
        let sink = unsafe { &*(user as *const ErrorSink) };
        if let Ok(mut first) = sink.first.lock() {
            first.get_or_insert((code, text));
        }
    });
}

/// Embree's memory monitor: tracks bytes in use and refuses allocations past the limit, which
/// makes Embree fail the build with RTC_ERROR_OUT_OF_MEMORY instead of the process being killed.
unsafe extern "C" fn on_memory(user: *mut c_void, bytes: isize, _post: bool) -> bool {
    std::panic::catch_unwind(|| {
        // SAFETY: `user` is the MemoryMonitor boxed in DeviceInner, alive as long as the device.
        let monitor = unsafe { &*(user as *const MemoryMonitor) };
        let now = monitor.in_use.fetch_add(bytes, Ordering::Relaxed) + bytes;
        match monitor.limit {
            Some(limit) if bytes > 0 && now > limit as isize => {
                monitor.in_use.fetch_sub(bytes, Ordering::Relaxed);
                monitor.exceeded.store(true, Ordering::Relaxed);
                false
            }
            _ => true,
        }
    })
    .unwrap_or(false)
}

fn last_error_message(device: sys::RTCDevice) -> Option<String> {
    // SAFETY: the shim returns either NULL or a NUL-terminated string owned by Embree that
    // stays valid until the next Embree call on this thread; it is copied at once.
    let ptr = unsafe { sys::lumiere_rtcLastErrorMessage(device) };
    if ptr.is_null() {
        return None;
    }
    // SAFETY: non-null, NUL-terminated (see above).
    let text = unsafe { CStr::from_ptr(ptr) }
        .to_string_lossy()
        .into_owned();
    (!text.is_empty()).then_some(text)
}

impl Device {
    /// A device with Embree's default configuration.
    pub fn new() -> Result<Self, Error> {
        Self::with_config("")
    }

    /// A device with an Embree config string such as `"threads=2,verbose=0"`.
    pub fn with_config(config: &str) -> Result<Self, Error> {
        Self::create(config, None)
    }

    /// A device whose acceleration structures may use at most `limit` bytes; a larger build
    /// fails with [`Error::MemoryLimit`].
    pub fn with_memory_limit(config: &str, limit: usize) -> Result<Self, Error> {
        Self::create(config, Some(limit))
    }

    fn create(config: &str, limit: Option<usize>) -> Result<Self, Error> {
        let c_config = CString::new(config).map_err(|_| Error::NulInConfig(config.to_string()))?;
        // SAFETY: `c_config` is a valid NUL-terminated string for the duration of the call.
        let raw = unsafe { sys::rtcNewDevice(c_config.as_ptr()) };
        if raw.is_null() {
            // SAFETY: with a NULL device, rtcGetDeviceError returns the thread's creation error.
            let code = ErrorCode::from_raw(unsafe { sys::rtcGetDeviceError(std::ptr::null_mut()) })
                .unwrap_or(ErrorCode::Unknown);
            let message = last_error_message(std::ptr::null_mut()).unwrap_or_else(|| {
                format!(
                    "Embree {} reports only the error code when device creation fails",
                    super::version()
                )
            });
            return Err(Error::DeviceCreation {
                config: config.to_string(),
                code,
                message,
            });
        }
        let inner = DeviceInner {
            raw,
            errors: Box::default(),
            memory: Box::new(MemoryMonitor {
                in_use: AtomicIsize::new(0),
                limit,
                exceeded: AtomicBool::new(false),
            }),
        };
        let sink = &*inner.errors as *const ErrorSink as *mut c_void;
        let monitor = &*inner.memory as *const MemoryMonitor as *mut c_void;
        // SAFETY: `raw` is a live device; `sink` and `monitor` point into boxes owned by
        // `inner`, which releases the device before freeing them (Drop order: `raw` first).
        unsafe {
            sys::rtcSetDeviceErrorFunction(raw, Some(on_error), sink);
            sys::rtcSetDeviceMemoryMonitorFunction(raw, Some(on_memory), monitor);
        }
        let device = Self {
            inner: Arc::new(inner),
        };
        device.check("device creation")?;
        Ok(device)
    }

    /// Whether `other` is a clone of this device (the same Embree handle).
    pub fn same(&self, other: &Device) -> bool {
        Arc::ptr_eq(&self.inner, &other.inner)
    }

    pub(crate) fn raw(&self) -> sys::RTCDevice {
        self.inner.raw
    }

    /// Whether Embree traces 16-wide packets natively here (`RTC_DEVICE_PROPERTY_NATIVE_RAY16_SUPPORTED`:
    /// an AVX-512 CPU and a library built with AVX-512 kernels); else it emulates them.
    pub fn native_ray16(&self) -> bool {
        // SAFETY: the device is alive; reading a property has no side effect.
        let v = unsafe {
            sys::rtcGetDeviceProperty(
                self.inner.raw,
                sys::RTCDeviceProperty::RTC_DEVICE_PROPERTY_NATIVE_RAY16_SUPPORTED,
            )
        };
        v == 1
    }

    /// Bytes Embree currently reports in use on this device.
    pub fn memory_in_use(&self) -> usize {
        self.inner.memory.in_use.load(Ordering::Relaxed).max(0) as usize
    }

    /// Returns the first error Embree reported since the last check, and clears it.
    pub(crate) fn check(&self, during: &'static str) -> Result<(), Error> {
        // SAFETY: the device is alive; rtcGetDeviceError reads and clears this thread's code.
        let code = unsafe { sys::rtcGetDeviceError(self.inner.raw) };
        let recorded = self
            .inner
            .errors
            .first
            .lock()
            .ok()
            .and_then(|mut e| e.take());
        if self.inner.memory.exceeded.swap(false, Ordering::Relaxed) {
            if let Some(limit) = self.inner.memory.limit {
                return Err(Error::MemoryLimit { limit });
            }
        }
        match (recorded, ErrorCode::from_raw(code)) {
            (Some((code, message)), _) => Err(Error::Embree {
                during,
                code,
                message,
            }),
            (None, Some(code)) => Err(Error::Embree {
                during,
                code,
                message: last_error_message(self.inner.raw).unwrap_or_default(),
            }),
            (None, None) => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_device_is_created() {
        let d = Device::new().unwrap();
        let d2 = d.clone();
        drop(d);
        assert!(d2.check("nothing").is_ok());
    }

    #[test]
    fn invalid_config_is_an_error_not_a_panic() {
        let err = Device::with_config("threads=abc").unwrap_err();
        match &err {
            Error::DeviceCreation { config, .. } => assert_eq!(config, "threads=abc"),
            other => panic!("unexpected error {other:?}"),
        }
        assert!(err.to_string().contains("threads=abc"));
    }

    #[test]
    fn nul_in_config_is_refused() {
        assert!(matches!(
            Device::with_config("a\0b"),
            Err(Error::NulInConfig(_))
        ));
    }
}
