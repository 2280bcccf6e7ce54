/* Test stub (declarations only) for the firmware's app.h. */
#ifndef SKYDUEL_STUB_APP_H
#define SKYDUEL_STUB_APP_H
void appMain(void);
#endif
