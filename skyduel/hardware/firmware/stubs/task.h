/* Test stub (declarations only) for FreeRTOS task.h. */
#ifndef SKYDUEL_STUB_TASK_H
#define SKYDUEL_STUB_TASK_H
#include "FreeRTOS.h"
TickType_t xTaskGetTickCount(void);
void vTaskDelayUntil(TickType_t *previousWakeTime, TickType_t increment);
#endif
