/* Test stub (declarations only) for the firmware's crtp_commander_high_level.h. */
#ifndef SKYDUEL_STUB_CRTP_COMMANDER_HIGH_LEVEL_H
#define SKYDUEL_STUB_CRTP_COMMANDER_HIGH_LEVEL_H
#include <stdbool.h>
int crtpCommanderHighLevelLand(const float absoluteHeight_m, const float duration_s);
int crtpCommanderHighLevelStop(void);
int crtpCommanderHighLevelGoTo(const float x, const float y, const float z, const float yaw,
                               const float duration_s, const bool relative);
#endif
