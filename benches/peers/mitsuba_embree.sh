#!/bin/sh
# Builds a libembree3.so.3 that forwards Embree 3's C API to the Embree bundled with Mitsuba 3,
# whose symbols live in the C++ namespace `mitsuba`, so that lumiere can trace with that build:
#
#     sh benches/peers/mitsuba_embree.sh /tmp/mitsuba-embree
#     LD_LIBRARY_PATH=/tmp/mitsuba-embree lumiere render ...
#
# Only the functions lumiere calls are forwarded (`nm -D --undefined-only` of the binary).
set -e
OUT=${1:-/tmp/mitsuba-embree}
MI=$(python3 -c "import mitsuba, os; print(os.path.dirname(mitsuba.__file__))")
mkdir -p "$OUT/inc"
cp -r /usr/include/embree3 "$OUT/inc/"
sed -i -e 's|/\* #undef EMBREE_API_NAMESPACE \*/|#define EMBREE_API_NAMESPACE mitsuba|' \
  -e 's|#  define RTC_NAMESPACE $|#  define RTC_NAMESPACE mitsuba|' \
  -e 's|#  define RTC_NAMESPACE_BEGIN namespace  {|#  define RTC_NAMESPACE_BEGIN namespace mitsuba {|' \
  -e 's|#  define RTC_NAMESPACE_USE using namespace ;|#  define RTC_NAMESPACE_USE using namespace mitsuba;|' \
  "$OUT/inc/embree3/rtcore_config.h"
cat > "$OUT/forward.cpp" <<'CPP'
#include <stddef.h>
#include <sys/types.h>
#include "embree3/rtcore.h"
namespace m = mitsuba;
extern "C" {
m::RTCDevice rtcNewDevice(const char* c) { return m::rtcNewDevice(c); }
void rtcReleaseDevice(m::RTCDevice d) { m::rtcReleaseDevice(d); }
ssize_t rtcGetDeviceProperty(m::RTCDevice d, m::RTCDeviceProperty p) { return m::rtcGetDeviceProperty(d, p); }
m::RTCError rtcGetDeviceError(m::RTCDevice d) { return m::rtcGetDeviceError(d); }
void rtcSetDeviceErrorFunction(m::RTCDevice d, m::RTCErrorFunction f, void* u) { m::rtcSetDeviceErrorFunction(d, f, u); }
void rtcSetDeviceMemoryMonitorFunction(m::RTCDevice d, m::RTCMemoryMonitorFunction f, void* u) { m::rtcSetDeviceMemoryMonitorFunction(d, f, u); }
m::RTCScene rtcNewScene(m::RTCDevice d) { return m::rtcNewScene(d); }
void rtcReleaseScene(m::RTCScene s) { m::rtcReleaseScene(s); }
unsigned rtcAttachGeometry(m::RTCScene s, m::RTCGeometry g) { return m::rtcAttachGeometry(s, g); }
void rtcAttachGeometryByID(m::RTCScene s, m::RTCGeometry g, unsigned id) { m::rtcAttachGeometryByID(s, g, id); }
void rtcCommitScene(m::RTCScene s) { m::rtcCommitScene(s); }
void rtcGetSceneBounds(m::RTCScene s, m::RTCBounds* b) { m::rtcGetSceneBounds(s, b); }
void rtcSetSceneBuildQuality(m::RTCScene s, m::RTCBuildQuality q) { m::rtcSetSceneBuildQuality(s, q); }
void rtcSetSceneFlags(m::RTCScene s, m::RTCSceneFlags f) { m::rtcSetSceneFlags(s, f); }
m::RTCGeometry rtcNewGeometry(m::RTCDevice d, m::RTCGeometryType t) { return m::rtcNewGeometry(d, t); }
void rtcReleaseGeometry(m::RTCGeometry g) { m::rtcReleaseGeometry(g); }
void rtcCommitGeometry(m::RTCGeometry g) { m::rtcCommitGeometry(g); }
void rtcSetGeometryBuildQuality(m::RTCGeometry g, m::RTCBuildQuality q) { m::rtcSetGeometryBuildQuality(g, q); }
void rtcSetGeometryInstancedScene(m::RTCGeometry g, m::RTCScene s) { m::rtcSetGeometryInstancedScene(g, s); }
void rtcSetGeometryTransform(m::RTCGeometry g, unsigned t, m::RTCFormat f, const void* x) { m::rtcSetGeometryTransform(g, t, f, x); }
void rtcSetSharedGeometryBuffer(m::RTCGeometry g, m::RTCBufferType t, unsigned slot, m::RTCFormat f, const void* p, size_t o, size_t st, size_t n) { m::rtcSetSharedGeometryBuffer(g, t, slot, f, p, o, st, n); }
void rtcIntersect1(m::RTCScene s, m::RTCIntersectContext* c, m::RTCRayHit* r) { m::rtcIntersect1(s, c, r); }
void rtcOccluded1(m::RTCScene s, m::RTCIntersectContext* c, m::RTCRay* r) { m::rtcOccluded1(s, c, r); }
void rtcIntersect8(const int* v, m::RTCScene s, m::RTCIntersectContext* c, m::RTCRayHit8* r) { m::rtcIntersect8(v, s, c, r); }
void rtcOccluded8(const int* v, m::RTCScene s, m::RTCIntersectContext* c, m::RTCRay8* r) { m::rtcOccluded8(v, s, c, r); }
void rtcIntersect16(const int* v, m::RTCScene s, m::RTCIntersectContext* c, m::RTCRayHit16* r) { m::rtcIntersect16(v, s, c, r); }
void rtcOccluded16(const int* v, m::RTCScene s, m::RTCIntersectContext* c, m::RTCRay16* r) { m::rtcOccluded16(v, s, c, r); }
}
CPP
g++ -O2 -shared -fPIC -I"$OUT/inc" -o "$OUT/libembree3.so.3" "$OUT/forward.cpp" \
  -L"$MI" -lembree3 -Wl,-rpath,"$MI"
echo "$OUT/libembree3.so.3 -> $MI/libembree3.so"
