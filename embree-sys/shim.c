#include "shim.h"

#if RTC_VERSION_MAJOR >= 4
void lumiere_rtcInitIntersectArguments(struct RTCIntersectArguments* args) { rtcInitIntersectArguments(args); }
void lumiere_rtcInitOccludedArguments(struct RTCOccludedArguments* args) { rtcInitOccludedArguments(args); }
void lumiere_rtcInitRayQueryContext(struct RTCRayQueryContext* context) { rtcInitRayQueryContext(context); }
#else
void lumiere_rtcInitIntersectContext(struct RTCIntersectContext* context) { rtcInitIntersectContext(context); }
#endif

const char* lumiere_rtcLastErrorMessage(RTCDevice device)
{
#if RTC_VERSION >= 40300
  return rtcGetDeviceLastErrorMessage(device);
#else
  (void)device;
  return 0;
#endif
}
