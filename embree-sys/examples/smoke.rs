//! Raw-FFI smoke test of whichever Embree embree-sys was built against (3 or 4): one triangle in
//! shared vertex and index buffers, a ray that hits it at a known distance and barycentrics, one that
//! misses, `rtcOccluded1` both ways, and the shim's last-error message for a bad device config.
//! Prints every answer and exits non-zero on a wrong one.
//!
//! ```text
//! cargo run -p embree-sys --example smoke                      # Debian's Embree 3
//! eval "$(.ci/embree4-dir.sh target/embree4 | grep ^export)"   # an Embree 4 EMBREE_DIR
//! cargo run -p embree-sys --example smoke
//! ```
//!
//! The call forms differ by major: Embree 3 takes an `RTCIntersectContext` first, Embree 4 takes
//! optional `RTCIntersectArguments` / `RTCOccludedArguments` last. embree-sys's build script sets the
//! `embree4` cfg for the latter.

use embree_sys::*;
use std::ffi::{c_void, CStr};
use std::process::ExitCode;
use std::ptr;

/// `RTC_INVALID_GEOMETRY_ID`, a cast macro (`(unsigned int)-1`) that bindgen does not translate.
const INVALID_ID: u32 = u32::MAX;
/// Tolerance on t, u, v and Ng: Embree's single-precision triangle test is exact to a few ulps here.
const EPS: f32 = 1e-5;

/// The triangle (0,0,0), (1,0,0), (0,1,0), counter-clockwise seen from +z, so its geometry normal is
/// (0,0,1) (Embree's Ng is unnormalized: twice the area, 1 here). Three more floats of padding, because
/// Embree may read 16 bytes at the last vertex.
static VERTICES: [f32; 12] = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0];
static INDICES: [u32; 3] = [0, 1, 2];

/// From z = -1 along +2z: hits the plane z = 0 at t = 0.5, at the point (0.2, 0.3, 0), whose
/// barycentrics are u = 0.2 (weight of vertex 1) and v = 0.3 (weight of vertex 2).
const HIT_ORG: [f32; 3] = [0.2, 0.3, -1.0];
const HIT_DIR: [f32; 3] = [0.0, 0.0, 2.0];
const HIT_T: f32 = 0.5;
const HIT_UV: [f32; 2] = [0.2, 0.3];
/// Beside the triangle (x + y > 1): misses.
const MISS_ORG: [f32; 3] = [0.8, 0.8, -1.0];

/// Counts wrong answers and reports each line.
struct Checks {
    failed: u32,
}

impl Checks {
    fn check(&mut self, what: &str, ok: bool, detail: String) {
        println!("  [{}] {what}: {detail}", if ok { "ok" } else { "WRONG" });
        if !ok {
            self.failed += 1;
        }
    }
}

fn ray(org: [f32; 3], dir: [f32; 3]) -> RTCRay {
    RTCRay {
        org_x: org[0],
        org_y: org[1],
        org_z: org[2],
        tnear: 0.0,
        dir_x: dir[0],
        dir_y: dir[1],
        dir_z: dir[2],
        time: 0.0,
        tfar: f32::INFINITY,
        mask: u32::MAX,
        id: 0,
        flags: 0,
    }
}

fn ray_hit(org: [f32; 3], dir: [f32; 3]) -> RTCRayHit {
    let mut rh = RTCRayHit {
        ray: ray(org, dir),
        ..Default::default()
    };
    rh.hit.geomID = INVALID_ID;
    rh.hit.primID = INVALID_ID;
    rh.hit.instID[0] = INVALID_ID;
    rh
}

/// The shim's message for the last error, or None where this Embree keeps none (before 4.3).
fn last_error_message(device: RTCDevice) -> Option<String> {
    // SAFETY: `device` is a live device or NULL (which asks for the error of a failed rtcNewDevice);
    // the shim returns NULL or a NUL-terminated string that Embree owns until the next error.
    let msg = unsafe { lumiere_rtcLastErrorMessage(device) };
    if msg.is_null() {
        return None;
    }
    // SAFETY: non-null, NUL-terminated and still owned by Embree (no Embree call in between).
    let text = unsafe { CStr::from_ptr(msg) };
    Some(text.to_string_lossy().into_owned())
}

fn device_error(device: RTCDevice) -> RTCError {
    // SAFETY: `device` is a live device or NULL; both are valid arguments of rtcGetDeviceError.
    unsafe { rtcGetDeviceError(device) }
}

#[cfg(embree4)]
fn intersect(scene: RTCScene, rh: &mut RTCRayHit, with_args: bool) {
    if with_args {
        let mut context = RTCRayQueryContext::default();
        let mut args = RTCIntersectArguments::default();
        // SAFETY: both point to live, writable structs of the layout the shim was compiled against.
        unsafe {
            lumiere_rtcInitRayQueryContext(&mut context);
            lumiere_rtcInitIntersectArguments(&mut args);
        }
        args.context = &mut context;
        // SAFETY: `scene` is committed; `rh` is initialized as Embree requires (tnear <= tfar,
        // geomID and instID[0] invalid); `args` and the context it points to outlive the call.
        unsafe { rtcIntersect1(scene, rh, &mut args) };
    } else {
        // SAFETY: as above; NULL arguments mean Embree's defaults.
        unsafe { rtcIntersect1(scene, rh, ptr::null_mut()) };
    }
}

#[cfg(not(embree4))]
fn intersect(scene: RTCScene, rh: &mut RTCRayHit, _with_args: bool) {
    let mut context = RTCIntersectContext::default();
    // SAFETY: `context` is a live, writable struct of the layout the shim was compiled against.
    unsafe { lumiere_rtcInitIntersectContext(&mut context) };
    // SAFETY: `scene` is committed; `context` is initialized; `rh` is initialized as Embree requires.
    unsafe { rtcIntersect1(scene, &mut context, rh) };
}

#[cfg(embree4)]
fn occluded(scene: RTCScene, r: &mut RTCRay, with_args: bool) {
    if with_args {
        let mut args = RTCOccludedArguments::default();
        // SAFETY: `args` is a live, writable struct of the layout the shim was compiled against.
        unsafe { lumiere_rtcInitOccludedArguments(&mut args) };
        // SAFETY: `scene` is committed; `r` is a valid ray; `args` outlives the call.
        unsafe { rtcOccluded1(scene, r, &mut args) };
    } else {
        // SAFETY: as above; NULL arguments mean Embree's defaults.
        unsafe { rtcOccluded1(scene, r, ptr::null_mut()) };
    }
}

#[cfg(not(embree4))]
fn occluded(scene: RTCScene, r: &mut RTCRay, _with_args: bool) {
    let mut context = RTCIntersectContext::default();
    // SAFETY: `context` is a live, writable struct of the layout the shim was compiled against.
    unsafe { lumiere_rtcInitIntersectContext(&mut context) };
    // SAFETY: `scene` is committed; `context` is initialized; `r` is a valid ray.
    unsafe { rtcOccluded1(scene, &mut context, r) };
}

/// A committed scene holding the one triangle, its buffers shared (not copied) from the statics.
fn triangle_scene(device: RTCDevice, checks: &mut Checks) -> RTCScene {
    // SAFETY: `device` is live. The shared buffers are statics, so they outlive the scene, and are
    // large enough for the item counts given (the vertex buffer with 16-byte read padding).
    let (scene, geom_id) = unsafe {
        let geometry = rtcNewGeometry(device, RTCGeometryType::RTC_GEOMETRY_TYPE_TRIANGLE);
        rtcSetSharedGeometryBuffer(
            geometry,
            RTCBufferType::RTC_BUFFER_TYPE_VERTEX,
            0,
            RTCFormat::RTC_FORMAT_FLOAT3,
            VERTICES.as_ptr().cast::<c_void>(),
            0,
            3 * size_of::<f32>(),
            3,
        );
        rtcSetSharedGeometryBuffer(
            geometry,
            RTCBufferType::RTC_BUFFER_TYPE_INDEX,
            0,
            RTCFormat::RTC_FORMAT_UINT3,
            INDICES.as_ptr().cast::<c_void>(),
            0,
            3 * size_of::<u32>(),
            1,
        );
        rtcCommitGeometry(geometry);
        let scene = rtcNewScene(device);
        let geom_id = rtcAttachGeometry(scene, geometry);
        rtcReleaseGeometry(geometry);
        rtcCommitScene(scene);
        (scene, geom_id)
    };
    let err = device_error(device);
    checks.check(
        "build and commit",
        err == RTCError::RTC_ERROR_NONE && geom_id == 0,
        format!("geomID {geom_id}, device error {}", err.0),
    );
    scene
}

fn main() -> ExitCode {
    let mut checks = Checks { failed: 0 };
    println!(
        "Embree {EMBREE_VERSION} (major {EMBREE_MAJOR}, {} call forms)",
        if cfg!(embree4) {
            "Embree 4"
        } else {
            "Embree 3"
        }
    );

    // SAFETY: a NUL-terminated config string.
    let device = unsafe { rtcNewDevice(c"threads=1".as_ptr()) };
    if device.is_null() {
        println!(
            "  [WRONG] rtcNewDevice: NULL, error {} ({:?})",
            device_error(ptr::null_mut()).0,
            last_error_message(ptr::null_mut())
        );
        return ExitCode::FAILURE;
    }
    // SAFETY: `device` is live; RTC_DEVICE_PROPERTY_VERSION is a readable property.
    let lib_version =
        unsafe { rtcGetDeviceProperty(device, RTCDeviceProperty::RTC_DEVICE_PROPERTY_VERSION) };
    println!(
        "  library reports {}.{}.{}",
        lib_version / 10000,
        lib_version / 100 % 100,
        lib_version % 100
    );
    checks.check(
        "library major matches the headers",
        lib_version / 10000 == EMBREE_MAJOR as isize,
        format!("library {lib_version}, headers {EMBREE_VERSION}"),
    );

    let scene = triangle_scene(device, &mut checks);

    for with_args in [true, false] {
        // Embree 4: the hit ray passes initialized arguments (with a ray query context) in the first
        // round and NULL in the second; the miss ray the other way round.
        let (how, how_other) = match (cfg!(embree4), with_args) {
            (false, _) => ("intersect context", "intersect context"),
            (true, true) => ("initialized arguments", "NULL arguments"),
            (true, false) => ("NULL arguments", "initialized arguments"),
        };
        let mut rh = ray_hit(HIT_ORG, HIT_DIR);
        intersect(scene, &mut rh, with_args);
        let (h, t) = (rh.hit, rh.ray.tfar);
        let ng = [h.Ng_x, h.Ng_y, h.Ng_z];
        checks.check(
            &format!("rtcIntersect1 hit ({how})"),
            h.geomID == 0
                && h.primID == 0
                && h.instID[0] == INVALID_ID
                && (t - HIT_T).abs() < EPS
                && (h.u - HIT_UV[0]).abs() < EPS
                && (h.v - HIT_UV[1]).abs() < EPS
                && ng.iter().zip([0.0, 0.0, 1.0]).all(|(a, b)| (a - b).abs() < EPS),
            format!(
                "geomID {} primID {} instID {:#x} t {t} (want {HIT_T}) u {} v {} (want {HIT_UV:?}) Ng {ng:?}",
                h.geomID, h.primID, h.instID[0], h.u, h.v
            ),
        );

        let mut rh = ray_hit(MISS_ORG, HIT_DIR);
        intersect(scene, &mut rh, !with_args);
        checks.check(
            &format!("rtcIntersect1 miss ({how_other})"),
            rh.hit.geomID == INVALID_ID && rh.ray.tfar == f32::INFINITY,
            format!("geomID {:#x} tfar {}", rh.hit.geomID, rh.ray.tfar),
        );

        // Embree marks an occluded ray by setting tfar to -inf and leaves a free one alone.
        let mut r = ray(HIT_ORG, HIT_DIR);
        occluded(scene, &mut r, with_args);
        checks.check(
            &format!("rtcOccluded1 blocked ({how})"),
            r.tfar == f32::NEG_INFINITY,
            format!("tfar {}", r.tfar),
        );
        let mut r = ray(MISS_ORG, HIT_DIR);
        occluded(scene, &mut r, !with_args);
        checks.check(
            &format!("rtcOccluded1 free ({how_other})"),
            r.tfar == f32::INFINITY,
            format!("tfar {}", r.tfar),
        );
        if !cfg!(embree4) {
            break; // Embree 3 has one call form.
        }
    }
    checks.check(
        "no device error after tracing",
        device_error(device) == RTCError::RTC_ERROR_NONE,
        format!("{}", device_error(device).0),
    );

    // SAFETY: both handles are live and released once; nothing uses them afterwards.
    unsafe {
        rtcReleaseScene(scene);
        rtcReleaseDevice(device);
    }

    // A bad config: rtcNewDevice fails, and from 4.3 on Embree keeps a message for it.
    // SAFETY: a NUL-terminated config string.
    let bad = unsafe { rtcNewDevice(c"threads=abc".as_ptr()) };
    let msg = last_error_message(bad);
    let err = device_error(bad);
    let minor: u32 = EMBREE_VERSION
        .split('.')
        .nth(1)
        .and_then(|m| m.parse().ok())
        .unwrap_or(0);
    let keeps_messages = (EMBREE_MAJOR, minor) >= (4, 3);
    checks.check(
        "bad config \"threads=abc\"",
        bad.is_null()
            && err != RTCError::RTC_ERROR_NONE
            && if keeps_messages {
                msg.as_deref().is_some_and(|m| !m.is_empty())
            } else {
                msg.is_none()
            },
        format!("device {bad:?}, error {}, message {msg:?}", err.0),
    );
    if !bad.is_null() {
        // SAFETY: a live device, released once.
        unsafe { rtcReleaseDevice(bad) };
    }

    if checks.failed == 0 {
        println!("smoke: all answers right");
        ExitCode::SUCCESS
    } else {
        println!("smoke: {} wrong answer(s)", checks.failed);
        ExitCode::FAILURE
    }
}
