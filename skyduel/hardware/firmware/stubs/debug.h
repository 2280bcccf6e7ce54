/* Test stub (declarations only) for the firmware's debug.h. */
#ifndef SKYDUEL_STUB_DEBUG_H
#define SKYDUEL_STUB_DEBUG_H
int consolePrintf(const char *format, ...);
#define DEBUG_PRINT(...) consolePrintf(__VA_ARGS__)
#endif
