/* Out-of-line copies of Embree's RTC_FORCEINLINE helpers, compiled by build.rs against the very
 * headers bindgen reads, so their layout always matches the installed Embree. */
#ifndef LUMIERE_EMBREE_SHIM_H
#define LUMIERE_EMBREE_SHIM_H

#include "embree_include.h"

#if RTC_VERSION_MAJOR >= 4
void lumiere_rtcInitIntersectArguments(struct RTCIntersectArguments* args);
void lumiere_rtcInitOccludedArguments(struct RTCOccludedArguments* args);
void lumiere_rtcInitRayQueryContext(struct RTCRayQueryContext* context);
#else
void lumiere_rtcInitIntersectContext(struct RTCIntersectContext* context);
#endif

/* The message of the last error on `device` (or of a failed rtcNewDevice when `device` is NULL),
 * where this Embree keeps one (4.3 and later); NULL otherwise. */
const char* lumiere_rtcLastErrorMessage(RTCDevice device);

/* RTC_INVALID_GEOMETRY_ID is a cast expression bindgen cannot evaluate; this constant carries it. */
static const unsigned int LUMIERE_RTC_INVALID_GEOMETRY_ID = RTC_INVALID_GEOMETRY_ID;

#endif
