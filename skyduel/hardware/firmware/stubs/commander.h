/* Test stub (declarations only) for the firmware's commander.h. */
#ifndef SKYDUEL_STUB_COMMANDER_H
#define SKYDUEL_STUB_COMMANDER_H
#include "stabilizer_types.h"
#define COMMANDER_PRIORITY_DISABLE 0
#define COMMANDER_PRIORITY_HIGHLEVEL 1
#define COMMANDER_PRIORITY_CRTP 2
#define COMMANDER_PRIORITY_EXTRX 3
void commanderSetSetpoint(setpoint_t *setpoint, int priority);
void commanderRelaxPriority(void);
#endif
