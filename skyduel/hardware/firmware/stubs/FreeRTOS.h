/* Test stub (declarations only) for the firmware's FreeRTOS.h / FreeRTOSConfig.h. */
#ifndef SKYDUEL_STUB_FREERTOS_H
#define SKYDUEL_STUB_FREERTOS_H
#include <stdint.h>
typedef uint32_t TickType_t;
#define M2T(X) ((unsigned int)(X))
#define T2M(X) ((unsigned int)(X))
#endif
