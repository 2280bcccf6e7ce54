/* Test stub (declarations only) for the firmware's log.h. */
#ifndef SKYDUEL_STUB_LOG_H
#define SKYDUEL_STUB_LOG_H
#include <stdint.h>
#include <stdbool.h>
typedef uint16_t logVarId_t;
/* Invalid ids are 0xffff, as log.h documents. */
static inline bool logVarIdIsValid(logVarId_t varId) { return varId != 0xffffu; }
logVarId_t logGetVarId(const char *group, const char *name);
float logGetFloat(logVarId_t varid);
#endif
